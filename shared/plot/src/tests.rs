//! Tests of whole figures: size, colours, odd data and writing files.

use super::*;
use crate::chart::{draw_panel, Layout, PALETTE};

fn series(name: &str, points: Vec<(f64, f64)>) -> Series {
    Series {
        name: name.into(),
        points,
    }
}

fn chart(title: &str, series: Vec<Series>) -> Chart {
    Chart {
        title: title.into(),
        x_label: "step".into(),
        y_label: "loss".into(),
        series,
    }
}

fn loss_chart() -> Chart {
    let train = (0..200).map(|i| {
        let x = f64::from(i);
        (x, 2.0 * (-x / 40.0).exp() + 0.1)
    });
    let val = (0..20).map(|i| {
        let x = f64::from(i) * 10.0;
        (x, 2.2 * (-x / 50.0).exp() + 0.25)
    });
    chart(
        "loss",
        vec![
            series("train", train.collect()),
            series("val", val.collect()),
        ],
    )
}

/// Draws one chart as a single panel and reports where its parts went.
fn panel(c: &Chart) -> (RgbImage, Layout) {
    let mut img = RgbImage::new(400, 300);
    let area = Rect {
        x: 0,
        y: 0,
        w: 400,
        h: 300,
    };
    let layout = draw_panel(&mut Canvas::new(&mut img), area, c, 2);
    (img, layout)
}

/// Pixels of `colour` inside the plot area but outside the legend box.
fn curve_pixels(img: &RgbImage, layout: Layout, colour: Rgb<u8>) -> usize {
    let plot = layout.plot;
    img.enumerate_pixels()
        .filter(|&(x, y, p)| {
            let (x, y) = (x as i32, y as i32);
            *p == colour && plot.contains(x, y) && !layout.legend.is_some_and(|l| l.contains(x, y))
        })
        .count()
}

fn count(img: &RgbImage, colour: Rgb<u8>) -> usize {
    img.pixels().filter(|p| **p == colour).count()
}

#[test]
fn grid_has_expected_size() {
    let charts = vec![loss_chart(), loss_chart(), loss_chart()];
    assert_eq!(render(&charts, 2, (320, 240)).dimensions(), (640, 480));
    assert_eq!(render(&charts, 5, (320, 240)).dimensions(), (960, 240));
    assert_eq!(render(&charts, 0, (320, 240)).dimensions(), (320, 720));
}

#[test]
fn both_series_are_drawn_in_their_colours() {
    let (img, layout) = panel(&loss_chart());
    assert!(layout.legend.is_some());
    let first = curve_pixels(&img, layout, PALETTE[0]);
    let second = curve_pixels(&img, layout, PALETTE[1]);
    assert!(first > 300, "first series: {first} pixels");
    assert!(second > 300, "second series: {second} pixels");
    // And the legend shows both colours too.
    let legend = layout.legend.expect("legend");
    let in_legend = |c| {
        img.enumerate_pixels()
            .filter(|&(x, y, p)| *p == c && legend.contains(x as i32, y as i32))
            .count()
    };
    assert!(in_legend(PALETTE[0]) > 10 && in_legend(PALETTE[1]) > 10);
}

#[test]
fn legend_avoids_the_data() {
    // Falling loss leaves the top-right corner empty; rising accuracy the
    // bottom-right one.
    let (_, falling) = panel(&loss_chart());
    let up = chart(
        "acc",
        vec![series(
            "train",
            (0..100)
                .map(|i| (f64::from(i), f64::from(i).sqrt()))
                .collect(),
        )],
    );
    let (_, rising) = panel(&up);
    let (f, r) = (
        falling.legend.expect("legend"),
        rising.legend.expect("legend"),
    );
    assert!(f.y < falling.plot.y + falling.plot.h / 2, "{f:?}");
    let top_right =
        r.y < rising.plot.y + rising.plot.h / 2 && r.right() > rising.plot.x + rising.plot.w / 2;
    assert!(!top_right, "{r:?}");
}

#[test]
fn nan_and_infinite_points_are_skipped() {
    let c = chart(
        "nan",
        vec![series(
            "train",
            vec![
                (0.0, 1.0),
                (1.0, f64::NAN),
                (f64::INFINITY, 0.5),
                (2.0, 0.5),
                (3.0, f64::NEG_INFINITY),
                (4.0, 0.25),
            ],
        )],
    );
    let (img, layout) = panel(&c);
    assert!(curve_pixels(&img, layout, PALETTE[0]) > 50);
}

#[test]
fn chart_without_data_says_so() {
    let c = chart(
        "empty",
        vec![
            series("train", vec![]),
            series("nan", vec![(f64::NAN, 1.0)]),
        ],
    );
    let (img, layout) = panel(&c);
    assert_eq!(layout.legend, None);
    assert_eq!(count(&img, PALETTE[0]), 0);
    // The title and "no data" are drawn in dark and grey ink.
    assert!(img.pixels().filter(|p| p.0[0] < 200).count() > 50);
    let grey = img.pixels().filter(|p| p.0 == [0x80, 0x80, 0x80]).count();
    assert!(grey > 20, "no data text: {grey} pixels");
    assert_eq!(render(&[], 2, (200, 100)).dimensions(), (200, 100));
}

#[test]
fn single_point_and_flat_series_are_drawn() {
    let one = chart("one", vec![series("p", vec![(3.0, 7.0)])]);
    let (img, layout) = panel(&one);
    assert!(curve_pixels(&img, layout, PALETTE[0]) >= 9);

    let flat = chart(
        "flat",
        vec![series("c", (0..50).map(|i| (f64::from(i), 0.5)).collect())],
    );
    let (img, layout) = panel(&flat);
    assert!(curve_pixels(&img, layout, PALETTE[0]) > 300);
}

#[test]
fn empty_series_keeps_the_colours_of_the_others() {
    let c = chart(
        "gap",
        vec![
            series("none", vec![]),
            series("b", (0..10).map(|i| (f64::from(i), f64::from(i))).collect()),
        ],
    );
    let (img, layout) = panel(&c);
    assert_eq!(count(&img, PALETTE[0]), 0);
    assert!(curve_pixels(&img, layout, PALETTE[1]) > 100);
}

#[test]
fn tiny_and_huge_panels_do_not_panic() {
    let charts = [loss_chart()];
    assert_eq!(render(&charts, 1, (0, 0)).dimensions(), (1, 1));
    assert_eq!(render(&charts, 1, (30, 20)).dimensions(), (30, 20));
    let wide = chart(
        "extremes",
        vec![series("x", vec![(-1e300, f64::MIN), (1e300, f64::MAX)])],
    );
    assert_eq!(render(&[wide], 1, (120, 90)).dimensions(), (120, 90));
}

#[test]
fn save_png_round_trips() {
    let path = std::env::temp_dir().join(format!("gazeflow-plot-{}.png", std::process::id()));
    save_png(&[loss_chart(), loss_chart()], 2, (300, 200), &path).expect("save");
    let back = image::open(&path).expect("read back");
    std::fs::remove_file(&path).expect("clean up");
    assert_eq!((back.width(), back.height()), (600, 200));
}

#[test]
fn unwritable_path_names_the_path() {
    let path = Path::new("/proc/nonexistent/x.png");
    let err = save_png(&[loss_chart()], 1, (100, 80), path).expect_err("must fail");
    let msg = err.to_string();
    assert!(msg.contains("/proc/nonexistent/x.png"), "{msg}");
    assert!(matches!(err, PlotError::Io { .. }), "{err:?}");
}
