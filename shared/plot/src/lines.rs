//! One line-chart panel: title, axes with ticks and labels, the curves (with a dot at each
//! point when there are few), and a legend.

use crate::{draw_err, Chart, PlotError, PALETTE};
use plotters::coord::Shift;
use plotters::prelude::*;

/// Below this many points a series also gets a dot at each point.
const DOTS_BELOW: usize = 30;

/// Panels smaller than this get only their title: there is no room for axes.
const MIN_PANEL: (u32, u32) = (120, 90);

/// A series ready to draw: its palette index, name and finite points.
type Curve<'a> = (usize, &'a str, Vec<(f64, f64)>);

/// The finite points of each series with its palette index (series without any are left out).
fn finite(chart: &Chart) -> Vec<Curve<'_>> {
    chart
        .series
        .iter()
        .enumerate()
        .filter_map(|(i, s)| {
            let p: Vec<(f64, f64)> = s
                .points
                .iter()
                .copied()
                .filter(|(x, y)| x.is_finite() && y.is_finite())
                .collect();
            (!p.is_empty()).then_some((i, s.name.as_str(), p))
        })
        .collect()
}

/// `lo..hi` widened so a single value or a flat line gets a visible range, and kept finite.
pub(crate) fn range(lo: f64, hi: f64, pad: f64) -> std::ops::Range<f64> {
    let span = hi - lo;
    if !span.is_finite() {
        return -f64::MAX / 4.0..f64::MAX / 4.0;
    }
    if span <= f64::EPSILON * lo.abs().max(1.0) {
        let d = if lo == 0.0 { 0.5 } else { lo.abs() * 0.1 };
        return lo - d..hi + d;
    }
    lo - span * pad..hi + span * pad
}

/// An x tick label: whole numbers without a decimal point (epochs, steps), others with at most
/// three decimals (ticks are computed in floating point: 0.6000000000000001).
fn tick(v: &f64) -> String {
    if v.abs() >= 1e6 || (v.abs() < 1e-3 && *v != 0.0) {
        return format!("{v:.2e}");
    }
    let s = format!("{v:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.into()
    }
}

/// Draws `chart` into `area`.
pub(crate) fn draw(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    chart: &Chart,
    font: FontFamily<'static>,
) -> Result<(), PlotError> {
    area.fill(&WHITE).map_err(draw_err)?;
    let curves = finite(chart);
    let (w, h) = area.dim_in_pixel();
    let title_size = if w >= 360 { 17 } else { 13 };
    if curves.is_empty() || w < MIN_PANEL.0 || h < MIN_PANEL.1 {
        let text = if curves.is_empty() {
            format!("{} (no data)", chart.title)
        } else {
            chart.title.clone()
        };
        area.draw(&Text::new(text, (6, 6), (font, 13).into_font()))
            .map_err(draw_err)?;
        return Ok(());
    }
    let all = curves.iter().flat_map(|(_, _, p)| p.iter());
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y) in all {
        (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
    }
    let mut c = ChartBuilder::on(area)
        .caption(&chart.title, (font, title_size))
        .margin(8)
        .margin_right(24)
        .x_label_area_size(36)
        .y_label_area_size(56)
        .build_cartesian_2d(range(x0, x1, 0.0), range(y0, y1, 0.05))
        .map_err(draw_err)?;
    c.configure_mesh()
        .x_desc(chart.x_label.as_str())
        .y_desc(chart.y_label.as_str())
        .label_style((font, 12))
        .axis_desc_style((font, 13))
        .light_line_style(RGBColor(0xEE, 0xEE, 0xEE))
        .bold_line_style(RGBColor(0xDD, 0xDD, 0xDD))
        .x_labels(6)
        .x_label_formatter(&tick)
        .y_labels(6)
        .draw()
        .map_err(draw_err)?;
    for (i, name, points) in &curves {
        let colour = PALETTE[i % PALETTE.len()];
        let style = colour.stroke_width(2);
        c.draw_series(LineSeries::new(points.iter().copied(), style))
            .map_err(draw_err)?
            .label(*name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], style));
        if points.len() < DOTS_BELOW {
            c.draw_series(points.iter().map(|&p| Circle::new(p, 3, colour.filled())))
                .map_err(draw_err)?;
        }
    }
    c.configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.3))
        .label_font((font, 12))
        .draw()
        .map_err(draw_err)?;
    Ok(())
}
