//! A graph split across machines: two launchers (`--machine car`, `--machine ws`) linked over
//! zenoh, on loopback, over a veth pair between two network namespaces (root only; `#[ignore]`d
//! with a message elsewhere), and over mutual TLS. A link that drops: `tests/remote_flap.rs`.

mod common;

use common::remote::*;
use common::*;
use gazeflow_bench::netns;
use std::path::Path;
use std::process::{Output, Stdio};
use std::time::Duration;

/// The relay graph: frames from the car, relayed on the workstation, checked on the car.
fn relay_graph(name: &str, car: &str, ws: &str, tls: &str, frames: u32, report: &Path) -> String {
    relay_graph_sized(name, car, ws, tls, frames, (320, 240), report)
}

fn relay_graph_sized(
    name: &str,
    car: &str,
    ws: &str,
    tls: &str,
    frames: u32,
    (width, height): (u32, u32),
    report: &Path,
) -> String {
    format!(
        r#"name: {name}
machines:
  car:
    listen: {car}
    {tls_car}
  ws:
    connect: {ws}
    {tls_ws}
nodes:
  - id: cam
    path: test-pattern
    params: {{width: {width}, height: {height}, fps: 60, frames: {frames}}}
  - id: relay
    path: frame-relay
    machine: ws
    inputs:
      frame: {{source: cam/frame, policy: block}}
  - id: check
    path: frame-check
    inputs:
      frame: {{source: relay/frame, policy: block, codec: lz4}}
    params: {{expect_frames: {frames}, pattern_sequence: source, report: "{report}"}}
"#,
        tls_car = if tls.is_empty() {
            String::new()
        } else {
            "tls: {ca: ca.pem, cert: car.pem, key: car.key}".to_string()
        },
        tls_ws = if tls.is_empty() {
            String::new()
        } else {
            format!("tls: {{ca: {tls}, cert: ws.pem, key: ws.key}}")
        },
        report = report.display(),
    )
}

fn assert_relayed(report: &Path, frames: u64, car: &Output, ws: &Output) {
    assert!(car.status.success(), "car launcher failed:\n{}", text(car));
    assert!(ws.status.success(), "ws launcher failed:\n{}", text(ws));
    let r = read_report(report);
    assert_eq!(r["frames"], frames, "{r}");
    assert_eq!(r["corrupt"], 0, "{r}");
    assert_eq!(r["gaps"], 0, "{r}");
    assert_eq!(r["restarts_seen"], 0, "{r}");
}

#[test]
fn split_graph_over_loopback_keeps_every_frame_in_order() {
    let _one = serial();
    let dir = TestDir::new("remote-split");
    let port = free_port();
    let report = dir.path.join("report.json");
    let file = dir.write(
        "g.yaml",
        &relay_graph(
            "rm_split",
            &format!("tcp/127.0.0.1:{port}"),
            &format!("tcp/127.0.0.1:{port}"),
            "",
            120,
            &report,
        ),
    );
    let car = start(&dir.path, &file, "car", None, &[]);
    // The car's bridge is started (it waits for the workstation inside the barrier) before
    // the workstation dials it.
    wait_for_view(&dir.path, "rm_split-car", Duration::from_secs(120), |v| {
        node(v, "remote.car").pid.is_some()
    });
    let ws = start(&dir.path, &file, "ws", None, &[]);
    let (car, ws) = (finish(car, "car"), finish(ws, "ws"));
    assert_relayed(&report, 120, &car, &ws);
    assert!(text(&ws).contains("linked to machine car"), "{}", text(&ws));
    for name in ["rm_split-car", "rm_split-ws"] {
        assert!(
            shm_files(name).is_empty(),
            "{name} left {:?}",
            shm_files(name)
        );
    }
}

#[test]
fn check_names_an_unreachable_peer() {
    let _one = serial();
    let dir = TestDir::new("remote-check");
    let port = free_port();
    let report = dir.path.join("r.json");
    let file = dir.write(
        "g.yaml",
        &relay_graph(
            "rm_check",
            &format!("tcp/127.0.0.1:{port}"),
            &format!("tcp/127.0.0.1:{port}"),
            "",
            1,
            &report,
        ),
    );
    let out = gazeflow(
        &dir.path,
        &["check", file.to_str().expect("utf8"), "--machine", "ws"],
    )
    .output()
    .expect("check");
    let t = text(&out);
    assert_eq!(out.status.code(), Some(1), "{t}");
    assert!(
        t.contains(&format!(
            "connect tcp/127.0.0.1:{port} ... connection refused"
        )),
        "{t}"
    );
    assert!(t.contains("runs relay"), "{t}");
    let out = gazeflow(
        &dir.path,
        &["check", file.to_str().expect("utf8"), "--machine", "car"],
    )
    .output()
    .expect("check");
    assert!(out.status.success(), "{}", text(&out));
    let out = gazeflow(
        &dir.path,
        &["check", file.to_str().expect("utf8"), "--machine", "wks"],
    )
    .output()
    .expect("check");
    assert!(text(&out).contains("no machine `wks`"), "{}", text(&out));
    // The settings of a node of one machine's part, for starting it by hand.
    let out = gazeflow(
        &dir.path,
        &[
            "env",
            file.to_str().expect("utf8"),
            "--node",
            "relay",
            "--machine",
            "ws",
        ],
    )
    .output()
    .expect("env");
    let cfg: serde_json::Value = serde_json::from_slice(&out.stdout).expect("env prints JSON");
    assert_eq!(cfg["graph"], "rm_check-ws", "{cfg}");
    assert_eq!(
        cfg["inputs"]["frame"]["service"], "gazeflow/cam/frame",
        "{cfg}"
    );
}

fn openssl(dir: &Path, args: &[&str]) {
    let out = std::process::Command::new("openssl")
        .current_dir(dir)
        .args(args)
        .output()
        .expect("openssl is installed");
    assert!(
        out.status.success(),
        "openssl {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// A CA and two certificates for 127.0.0.1, signed by it (`prefix` names the CA files).
fn make_certs(dir: &Path, ca: &str, leaves: &[&str]) {
    let ec = [
        "-newkey",
        "ec",
        "-pkeyopt",
        "ec_paramgen_curve:prime256v1",
        "-nodes",
    ];
    let mut a = vec!["req", "-x509"];
    a.extend_from_slice(&ec);
    let (ca_key, ca_pem) = (format!("{ca}.key"), format!("{ca}.pem"));
    a.extend_from_slice(&[
        "-keyout",
        &ca_key,
        "-out",
        &ca_pem,
        "-days",
        "2",
        "-subj",
        "/CN=gazeflow test CA",
        "-addext",
        "basicConstraints=critical,CA:TRUE",
        "-addext",
        "keyUsage=critical,keyCertSign,cRLSign",
    ]);
    openssl(dir, &a);
    std::fs::write(dir.join("ext.cnf"), "subjectAltName=IP:127.0.0.1,DNS:localhost\nbasicConstraints=CA:FALSE\nextendedKeyUsage=serverAuth,clientAuth\nkeyUsage=digitalSignature\n").expect("ext");
    for leaf in leaves {
        let (key, csr, pem) = (
            format!("{leaf}.key"),
            format!("{leaf}.csr"),
            format!("{leaf}.pem"),
        );
        let mut r = vec!["req"];
        r.extend_from_slice(&ec);
        let subj = format!("/CN={leaf}");
        r.extend_from_slice(&["-keyout", &key, "-out", &csr, "-subj", &subj]);
        openssl(dir, &r);
        openssl(
            dir,
            &[
                "x509",
                "-req",
                "-in",
                &csr,
                "-CA",
                &ca_pem,
                "-CAkey",
                &ca_key,
                "-CAcreateserial",
                "-out",
                &pem,
                "-days",
                "2",
                "-extfile",
                "ext.cnf",
            ],
        );
    }
}

#[test]
fn split_graph_over_mutual_tls_and_strangers_are_refused() {
    let _one = serial();
    let dir = TestDir::new("remote-tls");
    make_certs(&dir.path, "ca", &["car", "ws"]);
    let port = free_port();
    let report = dir.path.join("report.json");
    let ep = format!("tls/127.0.0.1:{port}");
    let file = dir.write(
        "g.yaml",
        &relay_graph("rm_tls", &ep, &ep, "ca.pem", 60, &report),
    );
    let car = start(&dir.path, &file, "car", None, &[]);
    let ws = start(&dir.path, &file, "ws", None, &[]);
    let (car, ws) = (finish(car, "car"), finish(ws, "ws"));
    assert_relayed(&report, 60, &car, &ws);

    // A workstation whose certificate another CA signed is not let in.
    make_certs(&dir.path, "other", &["ws"]);
    let _ = std::fs::remove_file(&report);
    let file = dir.write(
        "g2.yaml",
        &relay_graph("rm_tls2", &ep, &ep, "other.pem", 60, &report),
    );
    let car = start(
        &dir.path,
        &file,
        "car",
        None,
        &["--remote-wait", "3", "--for", "7"],
    );
    let ws = start(
        &dir.path,
        &file,
        "ws",
        None,
        &["--remote-wait", "3", "--for", "7"],
    );
    let (_car, ws) = (finish(car, "car"), finish(ws, "ws"));
    let t = text(&ws);
    assert!(t.contains("waiting for machine car"), "{t}");
    assert!(t.contains("starting without machine car"), "{t}");
    assert!(!t.contains("linked to machine car"), "{t}");
    let r = read_report(&report);
    assert_eq!(r["frames"], 0, "{r}");
}

#[test]
#[ignore = "needs root for network namespaces; run with --include-ignored (CI does)"]
fn split_graph_between_two_namespaces_round_trips_full_frames() {
    let _one = serial();
    let pair = net_pair(2);
    let dir = TestDir::new("remote-veth");
    let report = dir.path.join("report.json");
    let ep = format!("tcp/{}:7447", netns::ADDR_A);
    let file = dir.write(
        "g.yaml",
        &relay_graph_sized("rm_veth", &ep, &ep, "", 150, (848, 480), &report),
    );
    let car = start(&dir.path, &file, "car", Some(&pair.a), &[]);
    let ws = start(&dir.path, &file, "ws", Some(&pair.b), &[]);
    let (car, ws) = (finish(car, "car"), finish(ws, "ws"));
    assert_relayed(&report, 150, &car, &ws);
}

#[test]
#[ignore = "needs python3 with eclipse-zenoh==1.10.2; run with --include-ignored (CI does)"]
fn python_program_subscribes_to_a_remote_edge_with_eclipse_zenoh() {
    let _one = serial();
    let has_zenoh = std::process::Command::new("python3")
        .args(["-c", "import zenoh"])
        .status()
        .is_ok_and(|s| s.success());
    require(
        has_zenoh,
        "python3 that can import zenoh (pip install eclipse-zenoh==1.10.2)",
    );
    let dir = TestDir::new("remote-python");
    let port = free_port();
    let file = dir.write(
        "g.yaml",
        &format!(
            "name: rm_py\nmachines:\n  car: {{listen: tcp/127.0.0.1:{port}}}\n  ws: {{connect: tcp/127.0.0.1:{port}}}\nnodes:\n  - id: cam\n    path: test-pattern\n    params: {{width: 64, height: 48, fps: 30, frames: 40}}\n  - id: check\n    path: frame-check\n    machine: ws\n    inputs: {{frame: {{source: cam/frame, policy: block}}}}\n"
        ),
    );
    // No workstation comes: the car starts without it, and the Python program is the reader.
    let car = start(&dir.path, &file, "car", None, &["--remote-wait", "6"]);
    let until = std::time::Instant::now() + Duration::from_secs(60);
    while std::net::TcpStream::connect(("127.0.0.1", port)).is_err() {
        assert!(std::time::Instant::now() < until, "the car never listened");
        std::thread::sleep(Duration::from_millis(50));
    }
    let script = workspace().join("examples/python/zenoh_subscribe.py");
    let py = std::process::Command::new("python3")
        .arg(&script)
        .args([
            &format!("tcp/127.0.0.1:{port}"),
            "gazeflow/rm_py/cam/frame/raw",
            "--count",
            "40",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("python3");
    let py = wait_output(py, Duration::from_secs(60));
    let car = finish(car, "car");
    let out = String::from_utf8_lossy(&py.stdout);
    assert!(
        py.status.success(),
        "{out}{}",
        String::from_utf8_lossy(&py.stderr)
    );
    let seqs: Vec<u64> = out
        .lines()
        .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
        .map(|v| {
            assert_eq!(v["magic"], "GZFL", "{v}");
            assert_eq!(v["width"], 64, "{v}");
            assert_eq!(v["producer"], "cam", "{v}");
            v["sequence"].as_u64().unwrap_or(u64::MAX)
        })
        .collect();
    assert_eq!(seqs, (0..40).collect::<Vec<u64>>(), "{out}");
    assert!(car.status.success(), "{}", text(&car));
}
