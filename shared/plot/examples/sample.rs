//! Renders a sample figure of made-up training curves, to look at the output
//! by eye: `cargo run -p gazeflow-plot --example sample -- /tmp/plot-sample.png`.

use std::path::PathBuf;

use gazeflow_plot::{save_png, Chart, PlotError, Series};

fn curve(name: &str, n: u32, f: impl Fn(f64) -> f64) -> Series {
    Series {
        name: name.into(),
        points: (0..n).map(|i| (f64::from(i), f(f64::from(i)))).collect(),
    }
}

fn main() -> Result<(), PlotError> {
    let path = std::env::args_os().nth(1).map_or_else(
        || std::env::temp_dir().join("plot-sample.png"),
        PathBuf::from,
    );
    let wiggle = |x: f64| 0.04 * (x * 0.05).sin() * (x * 0.013).cos();
    let charts = [
        Chart {
            title: "Loss (KLD)".into(),
            x_label: "step".into(),
            y_label: "loss".into(),
            series: vec![
                curve("train", 3000, |x| {
                    2.0 * (-x / 600.0).exp() + 0.3 + wiggle(x)
                }),
                Series {
                    name: "validation".into(),
                    points: (0..16)
                        .map(|i| {
                            let x = f64::from(i) * 200.0;
                            (x, 2.1 * (-x / 700.0).exp() + 0.42)
                        })
                        .collect(),
                },
            ],
        },
        Chart {
            title: "Metrics on validation set".into(),
            x_label: "epoch".into(),
            y_label: "score".into(),
            series: vec![
                curve("CC", 25, |x| 0.6 - 0.45 * (-x / 6.0).exp()),
                curve("SIM", 25, |x| 0.5 - 0.3 * (-x / 8.0).exp()),
                curve("NSS/10", 25, |x| 0.2 - 0.15 * (-x / 5.0).exp()),
            ],
        },
        Chart {
            title: "Learning rate".into(),
            x_label: "step".into(),
            y_label: "lr".into(),
            series: vec![curve("cosine", 3000, |x| {
                3e-4 * 0.5 * (1.0 + (std::f64::consts::PI * x / 3000.0).cos())
            })],
        },
        Chart {
            title: "Edge cases: flat, single point, NaN".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            series: vec![
                curve("flat", 10, |_| 1.5),
                Series {
                    name: "single".into(),
                    points: vec![(4.0, 1.55)],
                },
                Series {
                    name: "with NaN".into(),
                    points: vec![(0.0, 1.4), (3.0, f64::NAN), (6.0, 1.6), (9.0, 1.45)],
                },
            ],
        },
        Chart {
            title: "Nothing logged yet".into(),
            x_label: "step".into(),
            y_label: "loss".into(),
            series: vec![],
        },
    ];
    save_png(&charts, 2, (480, 320), &path)?;
    println!("wrote {}", path.display());
    Ok(())
}
