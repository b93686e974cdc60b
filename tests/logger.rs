//! The logger in real graphs: it records every output by default, the official Python reader
//! reads what it wrote, a kill -9 leaves a file that `gazeflow mcap recover` repairs, and a full
//! disk is a clear error that keeps what was written.

mod common;

use common::*;
use gazeflow_record::Recording;
use std::path::{Path, PathBuf};
use std::time::Duration;

fn only_recording(dir: &Path) -> PathBuf {
    let files: Vec<PathBuf> = std::fs::read_dir(dir)
        .expect("recordings dir")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "mcap"))
        .collect();
    assert_eq!(files.len(), 1, "{files:?}");
    files.into_iter().next().expect("one file")
}

fn count(rec: &Recording, topic: &str) -> u64 {
    rec.topics()
        .expect("topics")
        .iter()
        .find(|t| t.name == topic)
        .and_then(|t| t.messages)
        .unwrap_or(0)
}

const SOURCES: &str = "  - id: cam\n    path: camera-source\n    params: {frames: 40, pace: fast, width: 320, height: 180, scene_width: 320, scene_height: 180}\n  - id: heat\n    path: heatmap-aggregator\n    inputs:\n      gaze: {source: cam/gaze_truth, queue_size: 8, policy: block}\n    params: {width: 320, height: 180}\n";

#[test]
fn a_logger_with_no_inputs_records_every_output_and_python_reads_it() {
    let dir = TestDir::new("logger-all");
    let graph = format!("name: e2e_log\nnodes:\n{SOURCES}  - id: log\n    path: logger\n");
    let out = run_graph(&dir, &graph);
    assert!(out.status.success(), "{}", text(&out));
    let t = text(&out);
    assert!(
        t.contains(" INFO wrote ") && t.contains("recordings/"),
        "{t}"
    );
    let file = only_recording(&dir.path.join("recordings"));
    let rec = Recording::open(&file).expect("open");
    assert!(rec.summary().expect("summary").is_some());
    let names: Vec<String> = rec
        .topics()
        .expect("topics")
        .into_iter()
        .map(|t| t.name)
        .collect();
    for topic in [
        "cam/frame",
        "cam/scene",
        "cam/gaze",
        "cam/gaze_truth",
        "cam/labels",
        "cam/expert",
        "heat/attention",
    ] {
        assert!(names.iter().any(|n| n == topic), "{topic} not in {names:?}");
    }
    assert_eq!(count(&rec, "cam/frame"), 40);
    assert_eq!(count(&rec, "cam/gaze_truth"), 80);
    // Every frame decodes, in order, at the size the camera sent.
    let frames: Vec<_> = rec
        .samples(|t| t == "cam/frame")
        .expect("samples")
        .collect::<Result<_, _>>()
        .expect("decode");
    for (i, f) in frames.iter().enumerate() {
        assert_eq!(f.sample.header.sequence, i as u64);
        assert_eq!(f.sample.payload.len(), 16 + 320 * 180 * 3);
    }
    let info = run_with_timeout(
        gazeflow(
            &dir.path,
            &["mcap", "info", file.to_str().expect("utf8"), "--json"],
        ),
        Duration::from_secs(60),
    );
    assert!(info.status.success(), "{}", text(&info));
    let v: serde_json::Value = serde_json::from_slice(&info.stdout).expect("json");
    let frame = v["topics"]
        .as_array()
        .and_then(|ts| ts.iter().find(|t| t["topic"] == "cam/frame"))
        .expect("frame topic")
        .clone();
    assert_eq!(frame["messages"], 40);
    assert_eq!(frame["queue_dropped"], 0);
    assert_eq!(frame["transport_lost"], 0);
    assert!(
        frame["edge_p50_us"].as_f64().is_some_and(|x| x >= 0.0),
        "{frame}"
    );

    if std::process::Command::new("python3")
        .args(["-c", "import mcap, mcap_protobuf"])
        .status()
        .map(|s| s.success())
        .unwrap_or(false)
    {
        let py = std::process::Command::new("python3")
            .arg(workspace().join("examples/python/read_recording.py"))
            .arg(&file)
            .output()
            .expect("python3");
        assert!(py.status.success(), "{}", text(&py));
        let s: serde_json::Value = serde_json::from_slice(&py.stdout).expect("json");
        assert_eq!(s["topics"]["cam/frame"]["messages"], 40);
        assert_eq!(s["topics"]["heat/attention"]["size"][2], "mono8");
        assert_eq!(s["topics"]["cam/frame"]["last_sequence"], 39);
    } else {
        assert!(
            std::env::var_os("CI").is_none(),
            "python3 cannot import mcap"
        );
    }
}

#[test]
fn after_kill_9_of_the_logger_recover_gives_a_complete_file() {
    let dir = TestDir::new("logger-kill");
    let file = dir.path.join("crash.mcap");
    let graph = format!(
        "name: e2e_logkill\nnodes:\n  - id: cam\n    path: camera-source\n    params: {{pace: realtime, width: 320, height: 180}}\n  - id: log\n    path: logger\n    restart: never\n    inputs:\n      frame: cam/frame\n      gaze: cam/gaze\n    params: {{path: \"{}\", flush_secs: 0.2}}\n",
        file.display()
    );
    let g = dir.write("g.yaml", &graph);
    let launcher = spawn_graph(&dir.path, &g, &[]);
    let view = wait_for_input(&dir.path, "e2e_logkill", "log", "frame", 45);
    // Chunks are on disk (flushed every 0.2 s) before the kill.
    wait_for_file(&file, 256 * 1024, Duration::from_secs(60));
    let pid = node_pid(&view, "log").expect("logger pid");
    // SAFETY: killing a child process of the launcher we started.
    unsafe { libc::kill(pid as i32, libc::SIGKILL) };
    // The launcher has seen it die (restart: never) before it is stopped.
    wait_for_view(&dir.path, "e2e_logkill", Duration::from_secs(60), |v| {
        node(v, "log").status == NodeStatus::Failed
    });
    // SAFETY: as above, the launcher itself.
    unsafe { libc::kill(launcher.id() as i32, libc::SIGINT) };
    let _ = wait_output(launcher, Duration::from_secs(60));

    let crashed = Recording::open(&file).expect("open");
    assert!(crashed.summary().map(|s| s.is_none()).unwrap_or(true));
    let fixed = dir.path.join("fixed.mcap");
    let out = run_with_timeout(
        gazeflow(
            &dir.path,
            &[
                "mcap",
                "recover",
                file.to_str().expect("utf8"),
                fixed.to_str().expect("utf8"),
            ],
        ),
        Duration::from_secs(60),
    );
    assert!(out.status.success(), "{}", text(&out));
    let rec = Recording::open(&fixed).expect("open fixed");
    assert!(
        rec.summary().expect("summary").is_some(),
        "recovered file has a summary"
    );
    let frames: Vec<_> = rec
        .samples(|t| t == "cam/frame")
        .expect("samples")
        .collect::<Result<_, _>>()
        .expect("every recovered frame decodes");
    // 1.5 s at 30 FPS were received; all but the last unflushed 0.2 s must be there.
    assert!(frames.len() >= 30, "recovered {} frames", frames.len());
    for (i, f) in frames.iter().enumerate() {
        assert_eq!(
            f.sample.header.sequence, i as u64,
            "no hole in the recovered frames"
        );
    }
    assert!(count(&rec, "cam/gaze") >= 60);
}

#[test]
fn a_full_disk_is_a_clear_error_and_keeps_what_was_written() {
    use std::os::unix::process::CommandExt;
    let dir = TestDir::new("logger-full");
    let file = dir.path.join("full.mcap");
    let graph = format!(
        "name: e2e_logfull\nnodes:\n  - id: cam\n    path: camera-source\n    params: {{frames: 200, pace: fast, width: 320, height: 180}}\n  - id: log\n    path: logger\n    restart: never\n    inputs:\n      frame: {{source: cam/frame, queue_size: 8, policy: block}}\n    params: {{path: \"{}\", compression: none, chunk_mb: 1}}\n",
        file.display()
    );
    // Build the nodes first, without the limit (the compiler writes large files).
    let warm = run_graph(
        &dir,
        &format!(
            "name: e2e_logfull_build\nnodes:\n  - id: cam\n    path: camera-source\n    params: {{frames: 1, pace: fast, width: 64, height: 48}}\n  - id: log\n    path: logger\n    params: {{path: \"{}\"}}\n",
            dir.path.join("warm.mcap").display()
        ),
    );
    assert!(warm.status.success(), "{}", text(&warm));
    let g = dir.write("g.yaml", &graph);
    // A 12 MB file-size limit for the whole run stands in for a full disk: writes past it fail
    // (EFBIG) like they would with ENOSPC. Logs and the other nodes write far less.
    let mut cmd = gazeflow(&dir.path, &["run", "--no-build", g.to_str().expect("utf8")]);
    // SAFETY: setrlimit is async-signal-safe and only affects the child.
    unsafe {
        cmd.pre_exec(|| {
            let lim = libc::rlimit {
                rlim_cur: 12 << 20,
                rlim_max: 12 << 20,
            };
            if libc::setrlimit(libc::RLIMIT_FSIZE, &lim) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        });
    }
    let out = run_with_timeout(cmd, Duration::from_secs(120));
    let log = std::fs::read_to_string(dir.path.join(".gazeflow/logs/e2e_logfull/log.log"))
        .unwrap_or_default();
    assert!(!out.status.success(), "{}", text(&out));
    assert!(log.contains("File too large"), "{log}");
    assert!(log.contains("mcap recover"), "{log}");
    let fixed = dir.path.join("fixed.mcap");
    let rec_out = run_with_timeout(
        gazeflow(
            &dir.path,
            &[
                "mcap",
                "recover",
                file.to_str().expect("utf8"),
                fixed.to_str().expect("utf8"),
            ],
        ),
        Duration::from_secs(60),
    );
    assert!(rec_out.status.success(), "{}", text(&rec_out));
    let rec = Recording::open(&fixed).expect("open");
    let n = rec
        .samples(|t| t == "cam/frame")
        .expect("samples")
        .collect::<Result<Vec<_>, _>>()
        .expect("what was written decodes")
        .len();
    // 12 MB of 173 kB frames: the complete chunks before the limit hold at least 40 of them.
    assert!(n >= 40, "only {n} frames kept");
}

#[test]
fn split_files_each_stand_alone_and_a_logged_run_replays_byte_for_byte() {
    let dir = TestDir::new("logger-split");
    let base = dir.path.join("parts.mcap");
    let graph = format!(
        "name: e2e_logsplit\nnodes:\n{SOURCES}  - id: log\n    path: logger\n    inputs:\n      frame: {{source: cam/frame, queue_size: 8, policy: block}}\n      gaze: {{source: cam/gaze_truth, queue_size: 8, policy: block}}\n    params: {{path: \"{}\", split_mb: 2}}\n",
        base.display()
    );
    let out = run_graph(&dir, &graph);
    assert!(out.status.success(), "{}", text(&out));
    // 40 frames of 173 kB: about 7 MB, so at least three files of 2 MB.
    let mut parts = vec![base.clone()];
    parts.extend(
        (1..)
            .map(|i| dir.path.join(format!("parts_{i:03}.mcap")))
            .take_while(|p| p.exists()),
    );
    assert!(parts.len() >= 3, "{parts:?}");
    let mut frames = Vec::new();
    for p in &parts {
        let rec = Recording::open(p).expect("open part");
        assert!(
            rec.summary().expect("summary").is_some(),
            "{} has no summary",
            p.display()
        );
        frames.extend(
            rec.samples(|t| t == "cam/frame")
                .expect("samples")
                .collect::<Result<Vec<_>, _>>()
                .expect("decode"),
        );
    }
    assert_eq!(frames.len(), 40);
    for (i, f) in frames.iter().enumerate() {
        assert_eq!(f.sample.header.sequence, i as u64);
    }

    // Replay the first part through the camera source: the same bytes and lineage come out.
    let report = dir.path.join("report.json");
    let first: Vec<_> = Recording::open(&base)
        .expect("open")
        .samples(|t| t == "cam/frame")
        .expect("samples")
        .collect::<Result<_, _>>()
        .expect("decode");
    let replay = format!(
        "name: e2e_logreplay\nnodes:\n  - id: cam\n    path: camera-source\n    params: {{backend: mcap, path: \"{}\", pace: fast}}\n  - id: check\n    path: frame-check\n    inputs:\n      frame: {{source: cam/frame, queue_size: 4, policy: block}}\n    params: {{check_content: false, digests: true, report: \"{}\"}}\n",
        base.display(),
        report.display()
    );
    let out = run_graph(&dir, &replay);
    assert!(out.status.success(), "{}", text(&out));
    let r = read_report(&report);
    let digests = r["digests"].as_array().expect("digests");
    assert_eq!(digests.len(), first.len());
    for (d, f) in digests.iter().zip(&first) {
        let want = format!("{:016x}", xxhash_rust::xxh3::xxh3_64(&f.sample.payload));
        assert_eq!(d["xxh3"], want.as_str());
        assert_eq!(d["capture_ns"], f.sample.header.capture_ns);
    }
}

#[test]
fn gazeflow_replay_stands_in_for_the_recorded_camera_and_downstream_runs_again_identically() {
    let dir = TestDir::new("replay-graph");
    let first = dir.path.join("first.mcap");
    let second = dir.path.join("second.mcap");
    let graph = |log: &Path| {
        format!(
            "name: e2e_replay_graph\nnodes:\n{SOURCES}  - id: check\n    path: frame-check\n    inputs:\n      frame: {{source: cam/frame, queue_size: 4, policy: block}}\n    params: {{check_content: false, digests: true, report: \"{}\"}}\n  - id: log\n    path: logger\n    inputs:\n      frame: {{source: cam/frame, queue_size: 8, policy: block}}\n      gaze: {{source: cam/gaze_truth, queue_size: 8, policy: block}}\n      attention: {{source: heat/attention, queue_size: 8, policy: block}}\n    params: {{path: \"{}\"}}\n",
            dir.path.join("report.json").display(),
            log.display()
        )
    };
    let out = run_graph(&dir, &graph(&first));
    assert!(out.status.success(), "{}", text(&out));
    let g2 = dir.write(
        "replay.yaml",
        &graph(&second).replace("name: e2e_replay_graph", "name: e2e_replay_graph2"),
    );
    let out = run_with_timeout(
        gazeflow(
            &dir.path,
            &[
                "replay",
                first.to_str().expect("utf8"),
                g2.to_str().expect("utf8"),
                "--speed",
                "0",
            ],
        ),
        Duration::from_secs(300),
    );
    let t = text(&out);
    assert!(out.status.success(), "{t}");
    assert!(t.contains("cam replays from"), "{t}");
    let topic = |file: &Path, name: &str| -> Vec<gazeflow_record::Sample> {
        Recording::open(file)
            .expect("open")
            .samples(|t| t == name)
            .expect("samples")
            .map(|r| r.expect("decode").sample)
            .collect()
    };
    for name in ["cam/frame", "cam/gaze_truth"] {
        let (a, b) = (topic(&first, name), topic(&second, name));
        let seqs: Vec<u64> = b.iter().map(|x| x.header.sequence).collect();
        assert_eq!(a.len(), b.len(), "{name}: got sequences {seqs:?}\n{t}");
        for (x, y) in a.iter().zip(&b) {
            assert_eq!(x.payload, y.payload, "{name}");
            assert_eq!(x.header.capture_ns, y.header.capture_ns, "{name}");
        }
    }
    // The aggregator ran again on the replayed gaze: the same maps, byte for byte.
    let (a, b) = (
        topic(&first, "heat/attention"),
        topic(&second, "heat/attention"),
    );
    assert_eq!(a.len(), 80);
    assert_eq!(a.len(), b.len(), "{t}");
    assert!(
        a.iter().zip(&b).all(|(x, y)| x.payload == y.payload),
        "maps differ"
    );
}

#[test]
fn ctrl_c_finalises_the_recording_and_an_unwritable_path_is_a_clear_error() {
    let dir = TestDir::new("logger-sigint");
    let file = dir.path.join("live.mcap");
    let graph = format!(
        "name: e2e_logint\nnodes:\n  - id: cam\n    path: camera-source\n    params: {{pace: realtime, width: 320, height: 180}}\n  - id: log\n    path: logger\n    params: {{path: \"{}\"}}\n",
        file.display()
    );
    let g = dir.write("g.yaml", &graph);
    let launcher = spawn_graph(&dir.path, &g, &[]);
    wait_for_input(&dir.path, "e2e_logint", "log", "cam.frame", 20);
    // SAFETY: signalling the launcher we started, as Ctrl-C in its terminal would.
    unsafe { libc::kill(launcher.id() as i32, libc::SIGINT) };
    let out = wait_output(launcher, Duration::from_secs(60));
    let t = text(&out);
    assert!(t.contains(" INFO wrote "), "{t}");
    let rec = Recording::open(&file).expect("open");
    assert!(
        rec.summary().expect("readable").is_some(),
        "no summary after Ctrl-C"
    );
    assert!(count(&rec, "cam/frame") >= 20);

    let bad = "name: e2e_logbad\nnodes:\n  - id: cam\n    path: camera-source\n    params: {frames: 5, pace: fast, width: 64, height: 48}\n  - id: log\n    path: logger\n    restart: never\n    params: {path: /proc/gazeflow-cannot-write-here/x.mcap}\n";
    let out = run_graph(&dir, bad);
    assert!(!out.status.success());
    let log =
        std::fs::read_to_string(dir.path.join(".gazeflow/logs/e2e_logbad/log.log")).expect("log");
    assert!(
        log.contains("/proc/gazeflow-cannot-write-here"),
        "the error names the path: {log}"
    );
}

#[test]
fn compressed_images_are_foxglove_compressed_png_exact_and_jpeg_close() {
    let dir = TestDir::new("logger-codec");
    let log = |id: &str, codec: &str| {
        format!(
            "  - id: {id}\n    path: logger\n    inputs:\n      frame: {{source: cam/frame, queue_size: 8, policy: block}}\n      attention: {{source: heat/attention, queue_size: 8, policy: block}}\n    params: {{path: \"{}\", image_codec: {codec}}}\n",
            dir.path.join(format!("{id}.mcap")).display()
        )
    };
    let graph = format!(
        "name: e2e_logcodec\nnodes:\n{SOURCES}{}{}{}",
        log("raw", "raw"),
        log("png", "png"),
        log("jpeg", "jpeg")
    );
    let out = run_graph(&dir, &graph);
    assert!(out.status.success(), "{}", text(&out));
    let samples = |id: &str, topic: &str| -> Vec<gazeflow_record::Sample> {
        Recording::open(&dir.path.join(format!("{id}.mcap")))
            .expect("open")
            .samples(|t| t == topic)
            .expect("samples")
            .map(|r| r.expect("decode").sample)
            .collect()
    };
    let schema = |id: &str| {
        Recording::open(&dir.path.join(format!("{id}.mcap")))
            .expect("open")
            .topics()
            .expect("topics")
            .into_iter()
            .find(|t| t.name == "cam/frame")
            .map(|t| t.schema)
            .unwrap_or_default()
    };
    assert_eq!(schema("raw"), "foxglove.RawImage");
    assert_eq!(schema("png"), "foxglove.CompressedImage");
    assert_eq!(schema("jpeg"), "foxglove.CompressedImage");
    for topic in ["cam/frame", "heat/attention"] {
        let raw = samples("raw", topic);
        let png = samples("png", topic);
        let jpeg = samples("jpeg", topic);
        assert_eq!(raw.len(), png.len(), "{topic}");
        assert_eq!(raw.len(), jpeg.len(), "{topic}");
        for ((r, p), j) in raw.iter().zip(&png).zip(&jpeg) {
            assert_eq!(r.header, p.header, "{topic}");
            assert!(r.payload == p.payload, "{topic}: png is not lossless");
            assert_eq!(r.header, j.header, "{topic}");
            assert_eq!(r.payload.len(), j.payload.len(), "{topic}");
            let err: u64 = r.payload[16..]
                .iter()
                .zip(&j.payload[16..])
                .map(|(a, b)| u64::from(a.abs_diff(*b)))
                .sum();
            let mean = err as f64 / (r.payload.len() - 16) as f64;
            assert!(mean < 4.0, "{topic}: jpeg mean error {mean:.2}");
        }
    }
    let size = |id: &str| {
        std::fs::metadata(dir.path.join(format!("{id}.mcap")))
            .map(|m| m.len())
            .unwrap_or(0)
    };
    assert!(
        size("jpeg") * 2 < size("raw"),
        "jpeg {} raw {}",
        size("jpeg"),
        size("raw")
    );
}
