//! `gazeflow metrics` on image files: identical maps score perfectly, disjoint ones do not, and
//! a broken fixation file names its line.

mod common;

use common::*;

fn blob(w: u32, h: u32, cx: f32, cy: f32, two_sigma2: f32) -> image::GrayImage {
    image::GrayImage::from_fn(w, h, |x, y| {
        let r2 = (x as f32 - cx).powi(2) + (y as f32 - cy).powi(2);
        image::Luma([(255.0 * (-r2 / two_sigma2).exp()).round() as u8])
    })
}

fn metrics(dir: &TestDir, args: &[&str]) -> std::process::Output {
    let mut all = vec!["metrics"];
    all.extend_from_slice(args);
    run_with_timeout(
        gazeflow(&dir.path, &all),
        std::time::Duration::from_secs(60),
    )
}

#[test]
fn metrics_of_identical_disjoint_and_resized_maps() {
    let dir = TestDir::new("metrics");
    let p = |n: &str| dir.path.join(n).to_str().expect("utf8").to_string();
    blob(96, 64, 30.0, 30.0, 200.0)
        .save(p("a.png"))
        .expect("save");
    blob(96, 64, 80.0, 10.0, 200.0)
        .save(p("b.png"))
        .expect("save");
    blob(48, 32, 14.75, 14.75, 50.0)
        .save(p("half.png"))
        .expect("save");
    dir.write("fix.csv", "x,y\n30,30\n31,29\n");
    let json = |out: std::process::Output| -> serde_json::Value {
        assert!(out.status.success(), "{}", text(&out));
        serde_json::from_slice(&out.stdout).expect("json")
    };
    let same = json(metrics(
        &dir,
        &[
            "--pred",
            &p("a.png"),
            "--gt",
            &p("a.png"),
            "--fixations",
            &p("fix.csv"),
            "--json",
        ],
    ));
    assert!((same["cc"].as_f64().expect("cc") - 1.0).abs() < 1e-9);
    assert!((same["sim"].as_f64().expect("sim") - 1.0).abs() < 1e-9);
    assert!(same["kld"].as_f64().expect("kld").abs() < 1e-6);
    assert!(same["nss"].as_f64().expect("nss") > 3.0);
    let apart = json(metrics(
        &dir,
        &["--pred", &p("b.png"), "--gt", &p("a.png"), "--json"],
    ));
    assert!(apart["cc"].as_f64().expect("cc") < 0.1);
    assert!(apart["sim"].as_f64().expect("sim") < 0.2);
    assert!(apart["kld"].as_f64().expect("kld") > 1.0);
    assert!(apart["nss"].is_null(), "no fixations, no NSS");
    // A half-size prediction of the same blob is resized up and still agrees.
    let resized = json(metrics(
        &dir,
        &["--pred", &p("half.png"), "--gt", &p("a.png"), "--json"],
    ));
    assert!(resized["cc"].as_f64().expect("cc") > 0.95);
    let table = metrics(&dir, &["--pred", &p("a.png"), "--gt", &p("a.png")]);
    assert!(
        text(&table).contains("needs --fixations"),
        "{}",
        text(&table)
    );
    dir.write("bad.csv", "10,10\nten,eleven\n");
    let bad = metrics(
        &dir,
        &[
            "--pred",
            &p("a.png"),
            "--gt",
            &p("a.png"),
            "--fixations",
            &p("bad.csv"),
        ],
    );
    assert!(!bad.status.success());
    assert!(text(&bad).contains("bad.csv:2"), "{}", text(&bad));
}
