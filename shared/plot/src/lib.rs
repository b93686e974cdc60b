//! Figures of training runs and experiments as PNG files, drawn with `plotters` (its bitmap
//! backend) in the DejaVu Sans font shipped in this crate (through `ab_glyph`), so no system
//! font or C library is needed.
//!
//! - Training curves: a grid of [`Chart`] panels, one coloured line per [`Series`], with
//!   title, axis labels and legend ([`render`], [`save_png`]).
//! - Experiment results: [`Grouped`] means with error bars, one category per model on the x
//!   axis and one series per condition ([`save_grouped_png`]), as the paper's figures.
//!
//! ```
//! use gazeflow_plot::{render, Chart, Series};
//!
//! let loss = Chart {
//!     title: "loss".into(),
//!     x_label: "step".into(),
//!     y_label: "loss".into(),
//!     series: vec![Series {
//!         name: "train".into(),
//!         points: (0..100).map(|i| (f64::from(i), 1.0 / f64::from(i + 1))).collect(),
//!     }],
//! };
//! let img = render(&[loss], 2, (480, 320)).expect("drawn");
//! assert_eq!(img.dimensions(), (480, 320));
//! ```

mod grouped;
mod lines;

pub use grouped::{save_grouped_png, Grouped, GroupedSeries};

use image::codecs::png::PngEncoder;
use image::{ExtendedColorType, ImageEncoder, RgbImage};
use plotters::prelude::*;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// One named curve, e.g. the training loss of one run: the unit a legend entry and a colour
/// are given to.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Series {
    /// Name shown in the legend.
    pub name: String,
    /// `(x, y)` points in drawing order; points with a NaN or infinite coordinate are left
    /// out and the line joins their neighbours.
    pub points: Vec<(f64, f64)>,
}

/// One panel of a figure: the curves that share a pair of axes, e.g. train and validation
/// loss against the epoch.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Chart {
    /// Text above the panel.
    pub title: String,
    /// Text under the x axis.
    pub x_label: String,
    /// Text along the y axis.
    pub y_label: String,
    /// The curves; the n-th gets the n-th palette colour, and series with no finite point are
    /// skipped (also in the legend).
    pub series: Vec<Series>,
}

/// Why a figure could not be made, naming the file so the caller's log says which figure
/// failed and why.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The file could not be created or written (the OS error says why).
    #[error("cannot write plot {}: {source}", path.display())]
    Io {
        /// The file that was being written.
        path: PathBuf,
        /// What the operating system reported.
        source: std::io::Error,
    },
    /// The image could not be encoded as PNG.
    #[error("cannot encode plot {} as PNG: {source}", path.display())]
    Encode {
        /// The file that was being written.
        path: PathBuf,
        /// What the encoder reported.
        source: image::ImageError,
    },
    /// plotters could not draw the figure.
    #[error("cannot draw plot: {0}")]
    Draw(String),
}

/// Okabe-Ito colours, ordered so the first few differ most on white and for colour-blind
/// readers; series past the eighth reuse them in order.
pub(crate) const PALETTE: [RGBColor; 8] = [
    RGBColor(0x00, 0x72, 0xB2),
    RGBColor(0xD5, 0x5E, 0x00),
    RGBColor(0x00, 0x9E, 0x73),
    RGBColor(0xE6, 0x9F, 0x00),
    RGBColor(0xCC, 0x79, 0xA7),
    RGBColor(0x56, 0xB4, 0xE9),
    RGBColor(0x00, 0x00, 0x00),
    RGBColor(0xF0, 0xE4, 0x42),
];

/// The shipped font, registered with plotters once.
fn font() -> FontFamily<'static> {
    static REGISTERED: std::sync::Once = std::sync::Once::new();
    REGISTERED.call_once(|| {
        // The bytes are a valid font (a test draws text with them), so this cannot fail.
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            include_bytes!("../fonts/DejaVuSans.ttf"),
        );
    });
    FontFamily::SansSerif
}

pub(crate) fn draw_err<E: std::fmt::Debug>(e: E) -> PlotError {
    PlotError::Draw(format!("{e:?}"))
}

/// An image of `size` drawn by `draw` on a white background.
pub(crate) fn draw_image(
    size: (u32, u32),
    draw: impl FnOnce(&DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>) -> Result<(), PlotError>,
) -> Result<RgbImage, PlotError> {
    let (w, h) = (size.0.clamp(1, 1 << 14), size.1.clamp(1, 1 << 14));
    let mut buf = vec![255u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        draw(&root)?;
        root.present().map_err(draw_err)?;
    }
    RgbImage::from_raw(w, h, buf).ok_or_else(|| PlotError::Draw("image buffer size".into()))
}

/// Lays `charts` out row by row in a grid of `columns` panels (at least one, at most one per
/// chart) of `panel_size` pixels each, and draws them, so that related curves (loss, accuracy,
/// learning rate) end up in one figure. An empty `charts` gives one panel that reads "no
/// data".
pub fn render(
    charts: &[Chart],
    columns: usize,
    panel_size: (u32, u32),
) -> Result<RgbImage, PlotError> {
    let placeholder = [Chart::default()];
    let charts = if charts.is_empty() {
        &placeholder[..]
    } else {
        charts
    };
    let cols = columns.clamp(1, charts.len());
    let rows = charts.len().div_ceil(cols);
    let pw = panel_size.0.clamp(1, 1 << 12);
    let ph = panel_size.1.clamp(1, 1 << 12);
    let size = (pw * cols as u32, ph * rows as u32);
    draw_image(size, |root| {
        let panels = root.split_evenly((rows, cols));
        for (chart, area) in charts.iter().zip(panels.iter()) {
            lines::draw(area, chart, font())?;
        }
        Ok(())
    })
}

/// Writes `img` to `path` as PNG.
pub(crate) fn write_png(img: &RgbImage, path: &Path) -> Result<(), PlotError> {
    let io = |source| PlotError::Io {
        path: path.to_owned(),
        source,
    };
    let file = std::fs::File::create(path).map_err(io)?;
    let mut out = BufWriter::new(file);
    PngEncoder::new(&mut out)
        .write_image(
            img.as_raw(),
            img.width(),
            img.height(),
            ExtendedColorType::Rgb8,
        )
        .map_err(|source| PlotError::Encode {
            path: path.to_owned(),
            source,
        })?;
    out.flush().map_err(io)
}

/// Renders like [`render`] and writes the figure to `path` as PNG, so a training run can
/// leave its curves next to its checkpoints.
pub fn save_png(
    charts: &[Chart],
    columns: usize,
    panel_size: (u32, u32),
    path: &Path,
) -> Result<(), PlotError> {
    write_png(&render(charts, columns, panel_size)?, path)
}

#[cfg(test)]
mod tests;
