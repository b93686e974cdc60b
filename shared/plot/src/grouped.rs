//! Means with error bars by category, one series per condition: the paper's experiment
//! figures (models and ablations on the x axis, a score on the y axis, one colour per
//! brightness or budget).

use crate::lines::range;
use crate::{draw_err, draw_image, font, write_png, PlotError, PALETTE};
use plotters::prelude::*;
use std::path::Path;

/// One condition: its mean and spread in each category (`None` where it was not measured).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct GroupedSeries {
    /// Legend name (e.g. "brightness 75%").
    pub name: String,
    /// `(mean, standard deviation)` per category, in the categories' order.
    pub values: Vec<Option<(f64, f64)>>,
}

/// A figure of categories and series.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Grouped {
    /// Text above the figure.
    pub title: String,
    /// Text along the y axis.
    pub y_label: String,
    /// The x axis' categories (e.g. the models).
    pub categories: Vec<String>,
    /// The series, side by side within each category.
    pub series: Vec<GroupedSeries>,
}

/// Draws `fig` at `size` pixels and writes it to `path` as PNG.
pub fn save_grouped_png(fig: &Grouped, size: (u32, u32), path: &Path) -> Result<(), PlotError> {
    write_png(&render_grouped(fig, size)?, path)
}

/// The x position of series `s` of `n` in category `c`: spread over the middle 60%.
fn x_of(c: usize, s: usize, n: usize) -> f64 {
    let step = if n > 1 { 0.6 / (n - 1) as f64 } else { 0.0 };
    c as f64 - 0.3 * f64::from(u8::from(n > 1)) + step * s as f64
}

/// Every finite (series, category, mean, |sd|) of `fig` inside its categories.
fn finite_points(fig: &Grouped) -> Vec<(usize, usize, f64, f64)> {
    fig.series
        .iter()
        .enumerate()
        .flat_map(|(s, ser)| {
            ser.values.iter().enumerate().filter_map(move |(c, v)| {
                let (m, sd) = (*v)?;
                (m.is_finite() && sd.is_finite()).then_some((s, c, m, sd.abs()))
            })
        })
        .filter(|&(_, c, _, _)| c < fig.categories.len())
        .collect()
}

/// Draws `fig`.
pub fn render_grouped(fig: &Grouped, size: (u32, u32)) -> Result<image::RgbImage, PlotError> {
    let font = font();
    draw_image(size, |root| {
        root.fill(&WHITE).map_err(draw_err)?;
        let points = finite_points(fig);
        let top = points.iter().map(|p| p.2 + p.3).fold(0.0f64, f64::max);
        let bottom = points.iter().map(|p| p.2 - p.3).fold(0.0f64, f64::min);
        let n_cat = fig.categories.len().max(1);
        // Scores start at 0; a figure of zeros still gets a readable axis.
        let y = range(bottom, top.max(bottom + 0.05), 0.08);
        let mut c = ChartBuilder::on(root)
            .caption(&fig.title, (font, 18))
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(-0.6..(n_cat as f64 - 0.4), y)
            .map_err(draw_err)?;
        let names = fig.categories.clone();
        let label = move |x: &f64| {
            let i = x.round();
            if (x - i).abs() < 1e-6 && i >= 0.0 {
                names.get(i as usize).cloned().unwrap_or_default()
            } else {
                String::new()
            }
        };
        c.configure_mesh()
            .disable_x_mesh()
            .x_labels(n_cat * 2 + 1)
            .x_label_formatter(&label)
            .y_desc(fig.y_label.as_str())
            .label_style((font, 13))
            .axis_desc_style((font, 14))
            .light_line_style(RGBColor(0xEE, 0xEE, 0xEE))
            .bold_line_style(RGBColor(0xDD, 0xDD, 0xDD))
            .draw()
            .map_err(draw_err)?;
        let n = fig.series.len();
        for (s, ser) in fig.series.iter().enumerate() {
            let colour = PALETTE[s % PALETTE.len()];
            let mine: Vec<_> = points.iter().filter(|p| p.0 == s).collect();
            c.draw_series(mine.iter().map(|&&(_, cat, m, sd)| {
                ErrorBar::new_vertical(
                    x_of(cat, s, n),
                    m - sd,
                    m,
                    m + sd,
                    colour.stroke_width(2),
                    8,
                )
            }))
            .map_err(draw_err)?
            .label(ser.name.as_str())
            .legend(move |(x, y)| Circle::new((x + 8, y), 4, colour.filled()));
            c.draw_series(
                mine.iter()
                    .map(|&&(_, cat, m, _)| Circle::new((x_of(cat, s, n), m), 4, colour.filled())),
            )
            .map_err(draw_err)?;
        }
        c.configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK.mix(0.3))
            .label_font((font, 12))
            .draw()
            .map_err(draw_err)?;
        Ok(())
    })
}
