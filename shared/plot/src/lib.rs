//! Curves of training runs and experiments as PNG figures, with no system
//! fonts or C libraries.
//!
//! A figure is a grid of [`Chart`] panels, each with its title, axes with
//! "nice" ticks, axis labels, a legend and one coloured line per [`Series`].
//! [`render`] gives the image; [`save_png`] writes it to a file.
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
//! let img = render(&[loss], 2, (480, 320));
//! assert_eq!(img.dimensions(), (480, 320));
//! ```

mod axis;
mod chart;
mod draw;

use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use image::codecs::png::PngEncoder;
use image::{ExtendedColorType, ImageEncoder, Rgb, RgbImage};

use crate::draw::{Canvas, Rect};

/// One named curve, e.g. the training loss of one run: the unit a legend
/// entry and a colour are given to.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Series {
    /// Name shown in the legend.
    pub name: String,
    /// `(x, y)` points in drawing order; points with a NaN or infinite
    /// coordinate are left out and the line joins their neighbours.
    pub points: Vec<(f64, f64)>,
}

/// One panel of a figure: the curves that share a pair of axes, e.g. train
/// and validation loss against the step.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Chart {
    /// Text above the panel.
    pub title: String,
    /// Text under the x axis.
    pub x_label: String,
    /// Text along the y axis.
    pub y_label: String,
    /// The curves; the n-th gets the n-th palette colour, and series with no
    /// finite point are skipped (also in the legend).
    pub series: Vec<Series>,
}

/// Why a figure could not be written, naming the file so the caller's log
/// says which figure failed and why.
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
}

/// Lays `charts` out row by row in a grid of `columns` panels (at least one,
/// at most one per chart) of `panel_size` pixels each, and draws them, so
/// that related curves (loss, accuracy, learning rate) end up in one figure.
/// An empty `charts` gives a single panel that reads "no data".
pub fn render(charts: &[Chart], columns: usize, panel_size: (u32, u32)) -> RgbImage {
    let placeholder = [Chart::default()];
    let charts = if charts.is_empty() {
        &placeholder[..]
    } else {
        charts
    };
    let cols = columns.clamp(1, charts.len());
    let rows = charts.len().div_ceil(cols);
    // Keep every coordinate comfortably inside i32.
    let pw = panel_size.0.clamp(1, 1 << 14);
    let ph = panel_size.1.clamp(1, 1 << 14);
    let to_u32 = |n: usize| u32::try_from(n).unwrap_or(u32::MAX);
    let width = pw.saturating_mul(to_u32(cols));
    let height = ph.saturating_mul(to_u32(rows));
    let mut img = RgbImage::from_pixel(width, height, Rgb([255, 255, 255]));
    let mut canvas = Canvas::new(&mut img);
    let (pw, ph) = (
        i32::try_from(pw).unwrap_or(1),
        i32::try_from(ph).unwrap_or(1),
    );
    let title_scale = chart::title_scale(charts, (pw, ph));
    for (i, chart) in charts.iter().enumerate() {
        let (col, row) = (i % cols, i / cols);
        let area = Rect {
            x: i32::try_from(col).unwrap_or(0).saturating_mul(pw),
            y: i32::try_from(row).unwrap_or(0).saturating_mul(ph),
            w: pw,
            h: ph,
        };
        chart::draw_panel(&mut canvas, area, chart, title_scale);
    }
    img
}

/// Renders like [`render`] and writes the figure to `path` as PNG, so a
/// training run can leave its curves next to its checkpoints.
pub fn save_png(
    charts: &[Chart],
    columns: usize,
    panel_size: (u32, u32),
    path: &Path,
) -> Result<(), PlotError> {
    let img = render(charts, columns, panel_size);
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

#[cfg(test)]
mod tests;
