//! Layout and drawing of one chart panel: title, axes with ticks and labels,
//! the curves, and a legend placed where it hides the least data.

use image::Rgb;

use crate::axis::{nice_ticks, Ticks};
use crate::draw::{fit_text, text_width, Canvas, Rect, GLYPH};
use crate::{Chart, Series};

/// Okabe-Ito colours, reordered so the first few differ most on white and
/// for colour-blind readers; series past the eighth reuse them in order.
pub(crate) const PALETTE: [Rgb<u8>; 8] = [
    Rgb([0x00, 0x72, 0xB2]), // blue
    Rgb([0xD5, 0x5E, 0x00]), // vermillion
    Rgb([0x00, 0x9E, 0x73]), // bluish green
    Rgb([0xE6, 0x9F, 0x00]), // orange
    Rgb([0xCC, 0x79, 0xA7]), // reddish purple
    Rgb([0x56, 0xB4, 0xE9]), // sky blue
    Rgb([0x00, 0x00, 0x00]), // black
    Rgb([0xF0, 0xE4, 0x42]), // yellow
];

const WHITE: Rgb<u8> = Rgb([255, 255, 255]);
const INK: Rgb<u8> = Rgb([0x20, 0x20, 0x20]);
const FRAME: Rgb<u8> = Rgb([0x60, 0x60, 0x60]);
const GRID: Rgb<u8> = Rgb([0xE4, 0xE4, 0xE4]);
const MUTED: Rgb<u8> = Rgb([0x80, 0x80, 0x80]);

/// Outer gap between the panel edge and anything drawn in it.
const PAD: i32 = 8;
/// Length of a tick mark outside the frame.
const TICK: i32 = 4;
/// Gap between a tick mark and its label, and between labels.
const GAP: i32 = 4;
/// Series with fewer finite points than this get a dot at every point.
const DOT_BELOW: usize = 30;
/// Width of a curve in pixels.
const LINE_WIDTH: f64 = 2.0;
/// Radius of a point marker in pixels.
const DOT_RADIUS: f64 = 2.5;
/// Length of the line sample in a legend row.
const SWATCH: i32 = 18;

/// The finite points of one series with its colour, ready to draw.
struct Curve<'a> {
    name: &'a str,
    colour: Rgb<u8>,
    points: Vec<(f64, f64)>,
}

impl Curve<'_> {
    fn dotted(&self) -> bool {
        self.points.len() < DOT_BELOW
    }
}

/// Where the parts of a drawn panel ended up, so tests can look inside the
/// plot area without also counting the legend.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Layout {
    /// The framed area the curves are drawn in.
    pub plot: Rect,
    /// The legend box, if the chart had any data.
    pub legend: Option<Rect>,
}

/// `v` moved into `lo..=hi`, preferring `lo` when the range is empty (a
/// panel too small for its text), where `i32::clamp` would panic.
fn within(v: i32, lo: i32, hi: i32) -> i32 {
    v.min(hi).max(lo)
}

/// Keeps only the series with finite points and drops non-finite points; the
/// colour follows the series' position in the chart so it stays stable.
fn curves(series: &[Series]) -> Vec<Curve<'_>> {
    series
        .iter()
        .enumerate()
        .filter_map(|(i, s)| {
            let points: Vec<(f64, f64)> = s
                .points
                .iter()
                .copied()
                .filter(|(x, y)| x.is_finite() && y.is_finite())
                .collect();
            (!points.is_empty()).then(|| Curve {
                name: &s.name,
                colour: PALETTE[i % PALETTE.len()],
                points,
            })
        })
        .collect()
}

/// The text scale for the titles of a whole figure: large when every title
/// fits its panel that way, else normal, so that panels side by side look
/// alike.
pub(crate) fn title_scale(charts: &[Chart], panel: (i32, i32)) -> i32 {
    let fits = charts
        .iter()
        .all(|c| text_width(&c.title, 2) <= panel.0 - 2 * PAD);
    if fits && panel.1 >= 160 {
        2
    } else {
        1
    }
}

/// Draws `chart` into the panel rectangle `area` of the canvas, with its
/// title drawn at `title_scale` (see [`title_scale`]).
pub(crate) fn draw_panel(
    canvas: &mut Canvas<'_>,
    area: Rect,
    chart: &Chart,
    title_scale: i32,
) -> Layout {
    canvas.set_clip(area);
    canvas.fill_rect(area, WHITE);
    let curves = curves(&chart.series);

    let title = fit_text(&chart.title, area.w - 2 * PAD, title_scale);
    let title_h = if title.is_empty() {
        0
    } else {
        GLYPH * title_scale + PAD
    };

    let bounds = curves.iter().flat_map(|c| c.points.iter()).fold(
        None,
        |acc: Option<(f64, f64, f64, f64)>, &(x, y)| {
            Some(match acc {
                None => (x, x, y, y),
                Some((x0, x1, y0, y1)) => (x0.min(x), x1.max(x), y0.min(y), y1.max(y)),
            })
        },
    );
    let xt = bounds.map(|b| nice_ticks(b.0, b.1));
    let yt = bounds.map(|b| nice_ticks(b.2, b.3));

    // Room for the widest y tick label, the turned y label and the gaps.
    let y_label_w = yt.as_ref().map_or(0, |t| {
        t.labels.iter().map(|l| text_width(l, 1)).max().unwrap_or(0)
    });
    let y_title_w = if chart.y_label.is_empty() {
        0
    } else {
        GLYPH + GAP * 2
    };
    let x_title_h = if chart.x_label.is_empty() {
        0
    } else {
        GLYPH + GAP
    };
    let left = area.x + PAD + y_title_w + y_label_w + GAP + TICK;
    let top = area.y + PAD + title_h;
    let right = area.right() - PAD - PAD;
    let bottom = area.bottom() - PAD - x_title_h - GLYPH - GAP - TICK;
    let plot = Rect {
        x: left,
        y: top,
        w: (right - left).max(0),
        h: (bottom - top).max(0),
    };

    // The title is centred over the plot but kept inside the panel.
    let tw = text_width(&title, title_scale);
    let tx = within(
        plot.x + (plot.w - tw) / 2,
        area.x + PAD,
        area.right() - PAD - tw,
    );
    canvas.text(tx, area.y + PAD, &title, title_scale, INK);

    let (Some(xt), Some(yt)) = (xt, yt) else {
        let msg = "no data";
        let (cx, cy) = (area.x + area.w / 2, area.y + area.h / 2);
        canvas.text(cx - text_width(msg, 1) / 2, cy - GLYPH / 2, msg, 1, MUTED);
        return Layout { plot, legend: None };
    };
    if plot.w < 2 || plot.h < 2 {
        return Layout { plot, legend: None };
    }

    let map = |(x, y): (f64, f64)| -> (f64, f64) {
        let fx = (x - xt.min()) / (xt.max() - xt.min());
        let fy = (y - yt.min()) / (yt.max() - yt.min());
        (
            f64::from(plot.x) + 0.5 + fx * f64::from(plot.w - 1),
            f64::from(plot.bottom()) - 0.5 - fy * f64::from(plot.h - 1),
        )
    };
    draw_axes(canvas, area, plot, &xt, &yt, &map);
    draw_titles(canvas, area, plot, chart);

    // Curves may spill a few pixels past the frame so edge dots stay round.
    let old = canvas.set_clip(plot.grow(3).intersect(area));
    for c in &curves {
        let px: Vec<(f64, f64)> = c.points.iter().map(|&p| map(p)).collect();
        for w in px.windows(2) {
            canvas.line(w[0], w[1], LINE_WIDTH, c.colour);
        }
        if c.dotted() {
            for &p in &px {
                canvas.dot(p, DOT_RADIUS, c.colour);
            }
        }
    }
    canvas.set_clip(old);

    let legend = draw_legend(canvas, plot, &curves, &map);
    Layout { plot, legend }
}

/// Grid lines, the frame, tick marks and tick labels.
fn draw_axes(
    canvas: &mut Canvas<'_>,
    area: Rect,
    plot: Rect,
    xt: &Ticks,
    yt: &Ticks,
    map: &dyn Fn((f64, f64)) -> (f64, f64),
) {
    let xs: Vec<i32> = xt
        .values
        .iter()
        .map(|&v| map((v, yt.min())).0 as i32)
        .collect();
    let ys: Vec<i32> = yt
        .values
        .iter()
        .map(|&v| map((xt.min(), v)).1 as i32)
        .collect();
    for &x in &xs {
        canvas.fill_rect(
            Rect {
                x,
                y: plot.y,
                w: 1,
                h: plot.h,
            },
            GRID,
        );
    }
    for &y in &ys {
        canvas.fill_rect(
            Rect {
                x: plot.x,
                y,
                w: plot.w,
                h: 1,
            },
            GRID,
        );
    }
    canvas.stroke_rect(plot, FRAME);

    // Skip every other x label (or more) when they would touch.
    let widest = xt
        .labels
        .iter()
        .map(|l| text_width(l, 1))
        .max()
        .unwrap_or(0);
    let spacing = if xs.len() > 1 {
        (xs[1] - xs[0]).max(1)
    } else {
        plot.w.max(1)
    };
    let every = usize::try_from((widest + 2 * GAP) / spacing + 1)
        .unwrap_or(1)
        .max(1);
    let label_y = plot.bottom() + TICK + GAP;
    for (i, (&x, label)) in xs.iter().zip(&xt.labels).enumerate() {
        canvas.fill_rect(
            Rect {
                x,
                y: plot.bottom(),
                w: 1,
                h: TICK,
            },
            FRAME,
        );
        if i % every == 0 {
            let w = text_width(label, 1);
            let lx = within(x - w / 2, area.x, area.right() - w);
            canvas.text(lx, label_y, label, 1, INK);
        }
    }
    let y_every = if ys.len() > 1 && (ys[0] - ys[1]) < GLYPH + 2 {
        2
    } else {
        1
    };
    for (i, (&y, label)) in ys.iter().zip(&yt.labels).enumerate() {
        canvas.fill_rect(
            Rect {
                x: plot.x - TICK,
                y,
                w: TICK,
                h: 1,
            },
            FRAME,
        );
        if i % y_every == 0 {
            let w = text_width(label, 1);
            canvas.text(plot.x - TICK - GAP - w, y - GLYPH / 2, label, 1, INK);
        }
    }
}

/// The x label under the x tick labels and the turned y label left of the
/// y tick labels, both centred on the plot and shortened to fit it.
fn draw_titles(canvas: &mut Canvas<'_>, area: Rect, plot: Rect, chart: &Chart) {
    let xl = fit_text(&chart.x_label, plot.w, 1);
    let w = text_width(&xl, 1);
    let y = area.bottom() - PAD - GLYPH;
    canvas.text(plot.x + (plot.w - w) / 2, y, &xl, 1, INK);

    let yl = fit_text(&chart.y_label, plot.h, 1);
    let h = text_width(&yl, 1);
    canvas.text_up(area.x + PAD, plot.y + (plot.h + h) / 2, &yl, INK);
}

/// Draws the legend in whichever inner corner of the plot covers the fewest
/// curve samples, and returns its box.
fn draw_legend(
    canvas: &mut Canvas<'_>,
    plot: Rect,
    curves: &[Curve<'_>],
    map: &dyn Fn((f64, f64)) -> (f64, f64),
) -> Option<Rect> {
    let row_h = GLYPH + GAP;
    let max_rows = usize::try_from((plot.h - 2 * GAP) / row_h).unwrap_or(0);
    let rows = curves.len().min(max_rows);
    if rows == 0 {
        return None;
    }
    let name_room = plot.w * 2 / 3 - SWATCH - 3 * GAP;
    let names: Vec<String> = curves[..rows]
        .iter()
        .map(|c| fit_text(c.name, name_room.max(0), 1))
        .collect();
    let names_w = names.iter().map(|n| text_width(n, 1)).max().unwrap_or(0);
    let w = GAP + SWATCH + GAP + names_w + GAP;
    let h = i32::try_from(rows).unwrap_or(0) * row_h + GAP;
    let inset = GAP + 2;
    let corners = [
        (plot.right() - inset - w, plot.y + inset),
        (plot.x + inset, plot.y + inset),
        (plot.right() - inset - w, plot.bottom() - inset - h),
        (plot.x + inset, plot.bottom() - inset - h),
    ];
    let covered = |r: Rect| -> usize {
        let r = r.grow(GAP);
        curves
            .iter()
            .map(|c| {
                let px: Vec<(f64, f64)> = c.points.iter().map(|&p| map(p)).collect();
                let mut n = px.iter().filter(|p| r.contains_f(p.0, p.1)).count();
                for s in px.windows(2) {
                    for t in [0.25, 0.5, 0.75] {
                        let q = (
                            s[0].0 + t * (s[1].0 - s[0].0),
                            s[0].1 + t * (s[1].1 - s[0].1),
                        );
                        n += usize::from(r.contains_f(q.0, q.1));
                    }
                }
                n
            })
            .sum()
    };
    let boxes = corners.map(|(x, y)| Rect { x, y, w, h });
    let best = boxes.iter().copied().min_by_key(|&r| covered(r))?;

    canvas.fill_rect(best, WHITE);
    canvas.stroke_rect(best, MUTED);
    for (i, (c, name)) in (0..).zip(curves.iter().zip(&names)) {
        let y = best.y + GAP + i * row_h;
        let mid = f64::from(y) + f64::from(GLYPH) / 2.0;
        let x0 = f64::from(best.x + GAP);
        let x1 = x0 + f64::from(SWATCH);
        canvas.line((x0, mid), (x1, mid), LINE_WIDTH, c.colour);
        if c.dotted() {
            canvas.dot(((x0 + x1) / 2.0, mid), DOT_RADIUS, c.colour);
        }
        canvas.text(best.x + GAP + SWATCH + GAP, y, name, 1, INK);
    }
    Some(best)
}
