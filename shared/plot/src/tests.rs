use super::*;

fn chart(title: &str, series: Vec<Series>) -> Chart {
    Chart {
        title: title.into(),
        x_label: "epoch".into(),
        y_label: "loss".into(),
        series,
    }
}

fn series(name: &str, points: Vec<(f64, f64)>) -> Series {
    Series {
        name: name.into(),
        points,
    }
}

/// Pixels of `img` in `colour`.
fn count(img: &RgbImage, colour: RGBColor) -> usize {
    img.pixels()
        .filter(|p| p.0 == [colour.0, colour.1, colour.2])
        .count()
}

fn non_white(img: &RgbImage) -> usize {
    img.pixels().filter(|p| p.0 != [255, 255, 255]).count()
}

#[test]
fn grid_has_expected_size() {
    let charts = vec![chart("a", vec![]), chart("b", vec![]), chart("c", vec![])];
    let img = render(&charts, 2, (200, 150)).expect("drawn");
    assert_eq!(img.dimensions(), (400, 300));
    assert_eq!(
        render(&[], 3, (200, 150)).expect("drawn").dimensions(),
        (200, 150)
    );
}

#[test]
fn curves_are_drawn_in_their_palette_colours_with_text() {
    let a = series(
        "train",
        (0..50)
            .map(|i| (f64::from(i), f64::from(i).sqrt()))
            .collect(),
    );
    let b = series(
        "val",
        (0..50)
            .map(|i| (f64::from(i), 7.0 - f64::from(i) * 0.1))
            .collect(),
    );
    let img = render(&[chart("loss", vec![a, b])], 1, (480, 320)).expect("drawn");
    assert!(count(&img, PALETTE[0]) > 150, "first series");
    assert!(count(&img, PALETTE[1]) > 150, "second series");
    // Title, tick labels and legend text are drawn in dark ink somewhere.
    let dark = img.pixels().filter(|p| p.0.iter().all(|&v| v < 90)).count();
    assert!(dark > 300, "text and axes: {dark}");
}

#[test]
fn single_point_and_flat_series_are_drawn() {
    let one = series("one", vec![(3.0, 0.5)]);
    let flat = series("flat", (0..10).map(|i| (f64::from(i), 2.0)).collect());
    let img = render(
        &[chart("one", vec![one]), chart("flat", vec![flat])],
        2,
        (300, 200),
    )
    .expect("drawn");
    assert!(count(&img, PALETTE[0]) > 10);
    let nan = series("nan", vec![(f64::NAN, 1.0), (1.0, f64::INFINITY)]);
    let img = render(&[chart("nothing finite", vec![nan])], 1, (300, 200)).expect("drawn");
    assert_eq!(count(&img, PALETTE[0]), 0, "no finite point, no curve");
}

#[test]
fn tiny_and_huge_panels_do_not_panic() {
    let s = series("s", vec![(0.0, 1.0), (1.0, 2.0)]);
    for size in [(1, 1), (10, 300), (119, 89), (4000, 20)] {
        let img = render(&[chart("t", vec![s.clone()])], 1, size).expect("drawn");
        assert_eq!(img.dimensions(), size);
    }
    let wide = series("w", vec![(-1e300, -1e300), (1e300, 1e300)]);
    assert!(render(&[chart("wide", vec![wide])], 1, (300, 200)).is_ok());
}

#[test]
fn save_png_round_trips() {
    let dir = std::env::temp_dir().join(format!("gazeflow-plot-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let path = dir.join("curves.png");
    let s = series(
        "s",
        (0..20).map(|i| (f64::from(i), f64::from(i * i))).collect(),
    );
    save_png(&[chart("c", vec![s])], 1, (320, 240), &path).expect("saved");
    let back = image::open(&path).expect("png").to_rgb8();
    assert_eq!(back.dimensions(), (320, 240));
    assert!(non_white(&back) > 1000);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn unwritable_path_names_the_path() {
    let path = Path::new("/nonexistent-dir/x/curves.png");
    let e = save_png(&[], 1, (100, 100), path).expect_err("cannot write");
    assert!(
        e.to_string().contains("/nonexistent-dir/x/curves.png"),
        "{e}"
    );
}

#[test]
fn grouped_means_get_a_point_and_a_bar_in_their_colour() {
    let fig = Grouped {
        title: "mAP by model".into(),
        y_label: "mAP@.5:.95".into(),
        categories: vec!["A".into(), "B".into()],
        series: vec![
            GroupedSeries {
                name: "75%".into(),
                values: vec![Some((0.5, 0.05)), Some((0.4, 0.1))],
            },
            GroupedSeries {
                name: "185%".into(),
                values: vec![Some((0.3, 0.0)), None],
            },
            GroupedSeries {
                name: "broken".into(),
                values: vec![Some((f64::NAN, 0.1))],
            },
        ],
    };
    let img = grouped::render_grouped(&fig, (640, 400)).expect("drawn");
    assert!(count(&img, PALETTE[0]) > 80, "two points with bars");
    assert!(count(&img, PALETTE[1]) > 30, "one point");
    let dir = std::env::temp_dir().join(format!("gazeflow-plot-g-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    save_grouped_png(&fig, (640, 400), &dir.join("g.png")).expect("saved");
    assert!(save_grouped_png(&Grouped::default(), (200, 100), &dir.join("empty.png")).is_ok());
    let _ = std::fs::remove_dir_all(&dir);
}
