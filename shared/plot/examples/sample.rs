//! Renders sample figures (made-up training curves and an error-bar chart) to look at the
//! output by eye: `cargo run -p gazeflow-plot --example sample -- /tmp/plot-sample.png`.

use gazeflow_plot::{save_grouped_png, save_png, Chart, Grouped, GroupedSeries, PlotError, Series};
use std::path::PathBuf;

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
    let charts = [
        Chart {
            title: "Loss".into(),
            x_label: "epoch".into(),
            y_label: "loss".into(),
            series: vec![
                curve("train", 60, |x| 2.0 * (-x / 12.0).exp() + 0.3),
                curve("validation", 60, |x| 2.1 * (-x / 14.0).exp() + 0.4),
            ],
        },
        Chart {
            title: "mAP".into(),
            x_label: "epoch".into(),
            y_label: "mAP".into(),
            series: vec![curve("mAP@.5", 20, |x| 0.8 * (1.0 - (-x / 5.0).exp()))],
        },
    ];
    save_png(&charts, 2, (480, 320), &path)?;
    let fig = Grouped {
        title: "Sample".into(),
        y_label: "score".into(),
        categories: vec!["model A".into(), "model B".into(), "model C".into()],
        series: (0..3)
            .map(|s| GroupedSeries {
                name: format!("condition {s}"),
                values: (0..3)
                    .map(|c| Some((0.3 + 0.1 * f64::from(c) - 0.05 * f64::from(s), 0.03)))
                    .collect(),
            })
            .collect(),
    };
    save_grouped_png(&fig, (800, 480), &path.with_extension("grouped.png"))?;
    println!("{}", path.display());
    Ok(())
}
