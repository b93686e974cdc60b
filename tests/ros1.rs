//! ROS 1 against a real master (Debian's `roscore`) and real ROS nodes (Debian's rospy): the
//! bridge's AckermannDriveStamped reach a rospy subscriber with the right md5 and values, a
//! rospy camera driver's Image and CompressedImage frames arrive through the `ros` camera
//! backend, and the master can be missing at start, killed and restarted mid-run.

mod common;

use common::*;
use gazeflow_msg::{DriveCommand, FrameInfo};
use gazeflow_record::Recording;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// The interpreter Debian's python3-rospy is installed for (the test venv has no rospy).
const PYTHON: &str = "/usr/bin/python3";
const DRIVE_TOPIC: &str = "/nav";
const CAMERA_TOPIC: &str = "/cam/image_raw";
const FIRST_BATCH: u64 = 1_700_000_000;
const SECOND_BATCH: u64 = 1_650_000_000;
const BATCH: u64 = 30;

fn require_ros() {
    let ok = Command::new(PYTHON)
        .args(["-c", "import rospy, sensor_msgs.msg"])
        .status()
        .is_ok_and(|s| s.success());
    require(
        ok,
        "rospy and sensor_msgs for /usr/bin/python3 (apt: python3-rospy python3-sensor-msgs)",
    );
    let ok = Command::new("which")
        .arg("roscore")
        .stdout(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    require(ok, "roscore (apt: ros-core)");
}

/// What every ROS process of the test shares: the master, loopback addresses, logs in `dir`.
fn ros_env(cmd: &mut Command, dir: &Path, port: u16) {
    cmd.env("ROS_MASTER_URI", format!("http://127.0.0.1:{port}"))
        .env("ROS_IP", "127.0.0.1")
        .env("ROS_HOME", dir.join("ros"))
        .env("ROS_LOG_DIR", dir.join("ros/log"))
        .env("PYTHONUNBUFFERED", "1");
}

/// A `roscore` and the master and rosout it starts (in sessions of their own), killed together.
struct Roscore(Child, u16, bool);

impl Roscore {
    fn start(dir: &Path, port: u16) -> Self {
        let mut cmd = Command::new("roscore");
        ros_env(&mut cmd, dir, port);
        let n = (1..).find(|n| !dir.join(format!("roscore-{n}.log")).exists());
        let log = dir.join(format!("roscore-{}.log", n.unwrap_or(0)));
        let log = std::fs::File::create(log).expect("log");
        cmd.args(["-p", &port.to_string()])
            .stdin(Stdio::null())
            .stdout(log.try_clone().expect("log"))
            .stderr(log);
        let core = Roscore(cmd.spawn().expect("start roscore"), port, false);
        wait_until(Duration::from_secs(60), "the ROS master to listen", || {
            std::net::TcpStream::connect(("127.0.0.1", port)).is_ok()
        });
        core
    }

    /// SIGKILL to roscore, the master and rosout: the master goes away without a word.
    fn kill(&mut self) {
        // Once: a later roscore on the same port carries the same master URI.
        if std::mem::replace(&mut self.2, true) {
            return;
        }
        // roslaunch starts each of its processes with setsid: find them by their master.
        // Twice, a moment apart: a roscore still starting may spawn rosout after the first look.
        for _ in 0..2 {
            self.kill_once();
            std::thread::sleep(Duration::from_millis(300));
        }
        let _ = self.0.wait();
        let port = self.1;
        wait_until(Duration::from_secs(10), "the master to be gone", || {
            std::net::TcpStream::connect(("127.0.0.1", port)).is_err()
        });
    }

    fn kill_once(&self) {
        let uri = format!("ROS_MASTER_URI=http://127.0.0.1:{}", self.1);
        for entry in std::fs::read_dir("/proc").expect("/proc").flatten() {
            let Ok(pid) = entry.file_name().to_string_lossy().parse::<i32>() else {
                continue;
            };
            let cmdline = std::fs::read(entry.path().join("cmdline")).unwrap_or_default();
            let cmdline = String::from_utf8_lossy(&cmdline);
            let environ = std::fs::read(entry.path().join("environ")).unwrap_or_default();
            // roslaunch hands its children the URI with a trailing slash.
            let ours = environ
                .split(|&b| b == 0)
                .any(|v| v.strip_suffix(b"/").unwrap_or(v) == uri.as_bytes());
            if ours
                && ["roscore", "rosmaster", "rosout"]
                    .iter()
                    .any(|p| cmdline.contains(p))
            {
                // SAFETY: signalling a process this test started (it carries our master).
                unsafe { libc::kill(pid, libc::SIGKILL) };
            }
        }
    }
}

impl Drop for Roscore {
    fn drop(&mut self) {
        self.kill();
    }
}

/// A python ROS node of tests/ros, killed when dropped.
struct Py(Child);

impl Py {
    fn start(dir: &Path, port: u16, script: &str, args: &[&str]) -> Self {
        let mut cmd = Command::new(PYTHON);
        ros_env(&mut cmd, dir, port);
        let name = args.last().copied().unwrap_or("py");
        let log = std::fs::File::create(dir.join(format!("{name}.log"))).expect("log");
        cmd.arg(workspace().join("tests/ros").join(script))
            .args(args)
            .stdin(Stdio::null())
            .stdout(log.try_clone().expect("log"))
            .stderr(log);
        Py(cmd.spawn().expect("start python"))
    }

    fn wait_success(mut self, limit: Duration, what: &str, dir: &Path, name: &str) {
        let start = Instant::now();
        loop {
            if let Some(status) = self.0.try_wait().expect("wait") {
                let log = std::fs::read_to_string(dir.join(format!("{name}.log")));
                assert!(status.success(), "{what}: {status}\n{log:?}");
                return;
            }
            assert!(start.elapsed() < limit, "{what}: still running");
            std::thread::sleep(Duration::from_millis(100));
        }
    }
}

impl Drop for Py {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// A rospy subscriber on the drive topic writing what it gets to NAME.jsonl.
struct Listener {
    _py: Py,
    file: PathBuf,
}

impl Listener {
    fn start(dir: &Path, port: u16, name: &str) -> Self {
        let file = dir.join(format!("{name}.jsonl"));
        let f = file.to_str().expect("utf8").to_string();
        let py = Py::start(dir, port, "listen.py", &[DRIVE_TOPIC, &f, name]);
        let ready = dir.join(format!("{name}.jsonl.ready"));
        wait_for(dir, Duration::from_secs(60), "rospy to subscribe", || {
            ready.exists()
        });
        Listener { _py: py, file }
    }

    fn rows(&self) -> Vec<serde_json::Value> {
        std::fs::read_to_string(&self.file)
            .unwrap_or_default()
            .lines()
            .filter_map(|l| serde_json::from_str(l).ok())
            .collect()
    }
}

/// The graph's launcher, stopped (Ctrl-C, then SIGKILL) if the test fails before it ends.
struct Launcher(Option<Child>);

impl Launcher {
    fn stop(mut self) -> std::process::Output {
        let child = self.0.take().expect("running");
        // SAFETY: signalling the launcher we started, as Ctrl-C in its terminal would.
        unsafe { libc::kill(child.id() as i32, libc::SIGINT) };
        wait_output(child, Duration::from_secs(60))
    }
}

impl Drop for Launcher {
    fn drop(&mut self) {
        if let Some(mut child) = self.0.take() {
            // SAFETY: as in `stop`.
            unsafe { libc::kill(child.id() as i32, libc::SIGINT) };
            let start = Instant::now();
            while child.try_wait().ok().flatten().is_none() {
                if start.elapsed() > Duration::from_secs(20) {
                    let _ = child.kill();
                }
                std::thread::sleep(Duration::from_millis(100));
            }
        }
    }
}

/// tests/ros/publish_images.py: one batch of frames on both camera topics, to its end.
fn camera_driver(dir: &Path, port: u16, first_sec: u64, name: &str) {
    let (first, count) = (first_sec.to_string(), BATCH.to_string());
    let driver = Py::start(
        dir,
        port,
        "publish_images.py",
        &[CAMERA_TOPIC, &first, &count, name],
    );
    driver.wait_success(Duration::from_secs(90), name, dir, name);
}

fn wait_until(limit: Duration, what: &str, mut ok: impl FnMut() -> bool) {
    let start = Instant::now();
    while !ok() {
        assert!(start.elapsed() < limit, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(100));
    }
}

/// Every log of the test: the ROS processes' (in `dir`) and the graph's nodes'.
fn logs(dir: &Path) -> String {
    let mut out = String::new();
    for d in [dir.to_path_buf(), dir.join(".gazeflow/logs/ros1_car")] {
        for e in std::fs::read_dir(&d).into_iter().flatten().flatten() {
            if e.file_name().to_string_lossy().ends_with(".log") {
                let text = std::fs::read_to_string(e.path()).unwrap_or_default();
                out += &format!("--- {}\n{text}\n", e.file_name().to_string_lossy());
            }
        }
    }
    out
}

/// Like [`wait_until`], with every log in the failure message.
fn wait_for(dir: &Path, limit: Duration, what: &str, mut ok: impl FnMut() -> bool) {
    let start = Instant::now();
    while !ok() {
        assert!(
            start.elapsed() < limit,
            "timed out waiting for {what}\n{}",
            logs(dir)
        );
        std::thread::sleep(Duration::from_millis(100));
    }
}

fn graph(port: u16, rec: &Path) -> String {
    format!(
        r#"name: ros1_car
nodes:
  - id: camera
    path: camera-source
    params: {{fps: 30, width: 96, height: 64, scene_width: 96, scene_height: 54}}
  - id: drive
    path: ros1-bridge
    inputs:
      command: {{source: camera/expert, queue_size: 16}}
    params: {{master_uri: "http://127.0.0.1:{port}", topic: "{DRIVE_TOPIC}", frame_id: car}}
  - id: raw
    path: camera-source
    params: {{backend: ros, path: "{CAMERA_TOPIC}", master_uri: "http://127.0.0.1:{port}"}}
  - id: png
    path: camera-source
    params: {{backend: ros, path: "{CAMERA_TOPIC}/compressed", master_uri: "http://127.0.0.1:{port}"}}
  - id: log
    path: logger
    params: {{path: "{rec}"}}
"#,
        rec = rec.display()
    )
}

/// tests/ros/publish_images.py's pattern: frame k's RGB at (x, y).
fn pattern(k: u64, x: u64, y: u64) -> [u8; 3] {
    [
        ((x * 5 + k) % 256) as u8,
        ((y * 9 + 2 * k) % 256) as u8,
        ((x + y + 3 * k) % 256) as u8,
    ]
}

/// Checks every frame a `ros` camera recorded against the publisher's pattern; how many came
/// from each batch.
fn check_frames(rec: &Recording, topic: &str, mono_every_third: bool) -> (usize, usize) {
    let mut batches = (0, 0);
    for (_, capture_ns, payload) in samples(rec, topic) {
        let (secs, rest) = (capture_ns / 1_000_000_000, capture_ns % 1_000_000_000);
        let batch = if secs < FIRST_BATCH {
            SECOND_BATCH
        } else {
            FIRST_BATCH
        };
        let k = secs - batch;
        assert!(
            k < BATCH && rest == k * 1000,
            "{topic}: unexpected stamp {capture_ns}"
        );
        let info = FrameInfo::read_from(&payload).expect("frame info");
        assert_eq!((info.width, info.height), (40, 24), "{topic}");
        let px = &payload[payload.len() - info.pixel_bytes()..];
        for (i, got) in px.chunks_exact(3).enumerate() {
            let (x, y) = (i as u64 % 40, i as u64 / 40);
            let mut want = pattern(k, x, y);
            if mono_every_third && k % 3 == 2 {
                want = [want[0]; 3];
            }
            assert_eq!(got, want, "{topic}: frame {k} pixel ({x}, {y})");
        }
        if batch == FIRST_BATCH {
            batches.0 += 1;
        } else {
            batches.1 += 1;
        }
    }
    batches
}

/// Every command rospy got is the expert's command of the frame its stamp names, with the
/// type and md5 of ackermann_msgs/AckermannDriveStamped; the stops are the rest, save at most
/// `lost` commands of frames whose expert message the logger's recording lacks.
fn check_commands(
    rows: &[serde_json::Value],
    (expert, lost): (&HashMap<u64, DriveCommand>, usize),
    who: &str,
) {
    let mut unmatched = 0;
    assert!(!rows.is_empty(), "{who} got nothing");
    for r in rows {
        assert_eq!(r["type"], "ackermann_msgs/AckermannDriveStamped", "{r}");
        assert_eq!(r["md5"], "1fd5d7f58889cefd44d29f6653240d0c", "{r}");
        assert_eq!(r["frame_id"], "car", "{r}");
        let stamp = r["stamp_ns"].as_u64().expect("stamp");
        // float32 on the wire; JSON's decimal of it rounds back to the same float32.
        let f32_of = |key: &str| r[key].as_f64().map(|v| v as f32);
        let (steering, speed) = (f32_of("steering"), f32_of("speed"));
        match expert.get(&stamp) {
            Some(c) => {
                assert_eq!(steering, Some(c.steering_rad), "{who}: {r}");
                assert_eq!(speed, Some(c.speed_mps), "{who}: {r}");
            }
            // A stop, or the command of a frame whose expert message the logger lost (a gap
            // in the recorded frame numbers: a loaded machine's logger drops its oldest).
            None if speed == Some(0.0) => {}
            None => {
                unmatched += 1;
                assert!(
                    unmatched <= lost,
                    "{who}: not a frame's command nor a stop ({lost} expert messages lost): {r}"
                );
            }
        }
    }
}

#[test]
#[ignore = "needs Debian's ros-core, python3-rospy and python3-sensor-msgs (tests/run installs them); run with --include-ignored (CI does)"]
fn the_car_stack_and_the_graph_talk_ros1_through_a_master_that_restarts() {
    require_ros();
    let dir = TestDir::new("ros1");
    let port = free_port();
    let rec = dir.path.join("rec.mcap");
    let file = dir.write("g.yaml", &graph(port, &rec));
    // No master yet: the graph starts all the same, its ROS nodes retrying.
    let mut cmd = gazeflow(&dir.path, &["run", file.to_str().expect("utf8")]);
    ros_env(&mut cmd, &dir.path, port);
    let launcher = Launcher(Some(
        cmd.stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("start the graph"),
    ));
    wait_for_input(&dir.path, "ros1_car", "drive", "command", 30);
    let mut core = Roscore::start(&dir.path, port);
    let a = Listener::start(&dir.path, port, "listener_a");
    wait_for(
        &dir.path,
        Duration::from_secs(30),
        "listener a's first commands",
        || a.rows().len() >= 20,
    );
    camera_driver(&dir.path, port, FIRST_BATCH, "driver_1");

    // The master goes away: the connection made through it keeps carrying commands.
    core.kill();
    let before = a.rows().len();
    std::thread::sleep(Duration::from_secs(2));
    let during = a.rows().len();
    assert!(
        during >= before + 20,
        "{before} -> {during} commands while the master was away"
    );

    // A new master knows nobody: nodes started now find us only if we registered again.
    core = Roscore::start(&dir.path, port);
    let b = Listener::start(&dir.path, port, "listener_b");
    wait_for(
        &dir.path,
        Duration::from_secs(30),
        "a subscriber after the restart",
        || b.rows().len() >= 10,
    );
    camera_driver(&dir.path, port, SECOND_BATCH, "driver_2");

    let out = launcher.stop();
    let t = text(&out);
    for id in ["drive", "raw", "png"] {
        let row = summary_row(&t, id);
        assert_eq!(row.get(2).copied(), Some("0"), "{id} restarted:\n{t}");
        // Stopped by itself within the grace period, its last stop sent.
        assert_eq!(row.get(3..5), Some(&["exit", "0"][..]), "{id}:\n{t}");
    }
    drop(core);

    let log = std::fs::read_to_string(dir.path.join(".gazeflow/logs/ros1_car/drive.log"))
        .expect("drive log");
    assert!(log.contains("cannot register with the ROS master"), "{log}");
    assert!(log.contains("registered again"), "{log}");

    let recording = Recording::open(&rec).expect("the logger's recording");
    let recorded = samples(&recording, "camera/expert");
    let frames: Vec<u64> = recorded.iter().map(|(seq, _, _)| *seq).collect();
    let span = match (frames.iter().min(), frames.iter().max()) {
        (Some(lo), Some(hi)) => (hi - lo + 1) as usize,
        _ => 0,
    };
    let lost = span.saturating_sub(frames.len());
    let expert: HashMap<u64, DriveCommand> = recorded
        .into_iter()
        .map(|(_, capture, p)| (capture, DriveCommand::decode(&p).expect("command")))
        .collect();
    let (rows_a, rows_b) = (a.rows(), b.rows());
    check_commands(&rows_a, (&expert, lost), "listener a");
    check_commands(&rows_b, (&expert, lost), "listener b");
    let last = rows_b.last().expect("rows");
    assert_eq!(last["speed"], 0.0, "the graph's end sends a stop: {last}");

    for (topic, mono) in [("raw/frame", true), ("png/frame", false)] {
        let (first, second) = check_frames(&recording, topic, mono);
        assert!(
            first >= 25 && second >= 25,
            "{topic}: {first} + {second} of {BATCH} + {BATCH} frames\n{t}\n{}",
            logs(&dir.path)
        );
    }
}
