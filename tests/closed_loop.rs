//! The simulator in closed loop: the expert's own commands fed back through the `command` input
//! drive as well as the built-in expert; a lockstep run with a policy is reproducible (same
//! seed, same model: the same frames, byte for byte); a policy that never answers makes the
//! car brake, and the stop is counted.

mod common;

use common::*;
use gazeflow_nn::Device;
use gazeflow_policy::{MarkSource, PolicyConfig, PolicyModel};
use gazeflow_record::Recording;

fn log(dir: &TestDir, graph: &str, node: &str) -> String {
    std::fs::read_to_string(dir.path.join(format!(".gazeflow/logs/{graph}/{node}.log")))
        .unwrap_or_default()
}

/// The number before `unit` in `line`, e.g. `number("drove 12.3 m", " m")`.
fn number(text: &str, unit: &str) -> f64 {
    let at = text
        .find(unit)
        .unwrap_or_else(|| panic!("no `{unit}` in {text}"));
    let head = &text[..at];
    let start = head
        .rfind(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-'))
        .map_or(0, |i| i + 1);
    head[start..]
        .parse()
        .unwrap_or_else(|_| panic!("no number before `{unit}` in {text}"))
}

#[test]
fn the_expert_fed_back_through_the_command_input_drives_as_well_as_the_built_in_one() {
    let dir = TestDir::new("closed-loop-expert");
    let graph = |name: &str, closed: bool| {
        let wiring = if closed {
            "    params: {backend: sim, seed: 8, frames: 150, pace: lockstep, actuation_delay_frames: 1}\n    inputs:\n      command: {source: camera/expert, queue_size: 16}\n"
        } else {
            "    params: {backend: sim, seed: 8, frames: 150, pace: fast}\n"
        };
        format!(
            "name: {name}\nnodes:\n  - id: camera\n    path: camera-source\n{wiring}  - id: sink\n    path: frame-check\n    inputs:\n      frame: {{source: camera/frame, queue_size: 4}}\n    params: {{check_content: false, width: 848, height: 480}}\n  - id: expert_sink\n    path: logger\n    params: {{path: \"{}/{name}.mcap\"}}\n    inputs:\n      expert: {{source: camera/expert, queue_size: 256}}\n",
            dir.path.display()
        )
    };
    let out = run_graph(&dir, &graph("open_loop", false));
    assert!(out.status.success(), "{}", text(&out));
    let open = log(&dir, "open_loop", "camera");
    let out = run_graph(&dir, &graph("closed_expert", true));
    assert!(out.status.success(), "{}", text(&out));
    let closed = log(&dir, "closed_expert", "camera");
    assert!(
        closed.contains("closed loop: the car follows `command`"),
        "{closed}"
    );
    assert!(closed.contains("0 stale stops"), "{closed}");
    assert!(closed.contains(" 0 off-track events"), "{closed}");
    let driven_open = number(&open, " m, ");
    let along = number(&closed, " m along the centre line");
    assert!(driven_open > 5.0, "{open}");
    assert!(
        (along - driven_open).abs() < 0.1 * driven_open,
        "closed loop {along} m vs open loop {driven_open} m\n{open}\n{closed}"
    );
    let lateral = number(&closed, " m\n");
    assert!(lateral < 0.25, "mean |lateral| {lateral} m\n{closed}");
}

fn policy(path: &std::path::Path) {
    let d = Device::flex();
    d.seed(21);
    let cfg = PolicyConfig::small(MarkSource::None);
    gazeflow_policy::checkpoint::save(&PolicyModel::new(&cfg, &d), &cfg, path).expect("policy");
}

fn frames_of(path: &std::path::Path) -> Vec<(u64, u64)> {
    let r = Recording::open(path).expect("open");
    r.samples(|t| t == "camera/frame")
        .expect("read")
        .map(|s| s.expect("decode"))
        .map(|s| {
            let h = xxhash_rust::xxh3::xxh3_64(&s.sample.payload);
            (s.sample.header.source_sequence, h)
        })
        .collect()
}

#[test]
fn a_lockstep_drive_with_a_policy_is_reproducible() {
    let dir = TestDir::new("closed-loop-policy");
    let model = dir.path.join("policy.bpk");
    policy(&model);
    let graph = |name: &str| {
        format!(
            "name: {name}
nodes:
  - id: camera
    path: camera-source
    params: {{backend: sim, seed: 9, frames: 40, pace: lockstep, command_timeout_ms: 3000}}
    inputs:
      command: {{source: policy/command, queue_size: 16}}
  - id: policy
    path: policy
    params: {{model: \"{}\", every_frame: true}}
    inputs:
      frame: {{source: camera/frame, queue_size: 4}}
  - id: log
    path: logger
    params: {{path: \"{}/{name}.mcap\"}}
    inputs:
      frame: {{source: camera/frame, queue_size: 64}}
      command: {{source: policy/command, queue_size: 64}}
",
            model.display(),
            dir.path.display()
        )
    };
    let mut runs = Vec::new();
    for name in ["lockstep_a", "lockstep_b"] {
        let out = run_graph(&dir, &graph(name));
        assert!(out.status.success(), "{}", text(&out));
        let camera = log(&dir, name, "camera");
        assert!(camera.contains("0 stale stops"), "{camera}");
        runs.push(frames_of(&dir.path.join(format!("{name}.mcap"))));
    }
    assert_eq!(runs[0].len(), 40);
    assert_eq!(runs[0], runs[1], "two lockstep drives differ");
}

#[test]
fn a_policy_that_stops_publishing_brakes_the_car_and_the_stop_is_counted() {
    let dir = TestDir::new("closed-loop-silent");
    let model = dir.path.join("policy.bpk");
    policy(&model);
    // The policy sees two frames of another camera, answers them, then has nothing more to
    // answer: the closed-loop camera gets two commands and then none.
    let graph = format!(
        "name: silent
nodes:
  - id: camera
    path: camera-source
    params: {{backend: sim, seed: 9, frames: 40, pace: lockstep, command_timeout_ms: 250}}
    inputs:
      command: {{source: policy/command, queue_size: 16}}
  - id: other
    path: camera-source
    params: {{backend: sim, seed: 2, frames: 2, pace: fast}}
  - id: policy
    path: policy
    params: {{model: \"{}\"}}
    inputs:
      frame: {{source: other/frame, queue_size: 4}}
",
        model.display()
    );
    let out = run_graph(&dir, &graph);
    assert!(out.status.success(), "{}", text(&out));
    let camera = log(&dir, "silent", "camera");
    assert!(camera.contains("1 stale stops"), "{camera}");
    let along = number(&camera, " m along the centre line");
    // Braking from about 1 m/s with the motor's 0.4 s lag: well under the metre and more that
    // 40 frames (1.3 s) of driving would give.
    assert!(along < 0.8, "{along} m\n{camera}");
}

#[test]
fn the_closed_loop_example_runs_the_policy_behind_the_projector_without_stalling() {
    let dir = TestDir::new("closed-loop-example");
    let model = dir.path.join("policy.bpk");
    let d = Device::flex();
    d.seed(22);
    let cfg = PolicyConfig::small(MarkSource::Recorded);
    gazeflow_policy::checkpoint::save(&PolicyModel::new(&cfg, &d), &cfg, &model).expect("policy");
    let example =
        std::fs::read_to_string(workspace().join("examples/closed-loop.yaml")).expect("example");
    let graph = example
        .replace("frames: 900", "frames: 45")
        .replace("models/policy-small.bpk", model.to_str().expect("utf8"))
        .replace(
            "    path: logger\n",
            &format!(
                "    path: logger\n    params: {{path: \"{}/run.mcap\"}}\n",
                dir.path.display()
            ),
        );
    assert!(
        graph.contains("frames: 45") && graph.contains("run.mcap"),
        "{graph}"
    );
    let out = run_graph(&dir, &graph);
    assert!(out.status.success(), "{}", text(&out));
    let camera = log(&dir, "closed_loop", "camera");
    // 43 frames need a command (the first two brake): none may go stale.
    assert!(camera.contains("0 stale stops"), "{camera}");
    let policy = log(&dir, "closed_loop", "policy");
    assert!(
        policy.contains("0 without their points in time"),
        "{policy}"
    );
    let r = Recording::open(&dir.path.join("run.mcap")).expect("recording");
    let commands = r.samples(|t| t == "policy/command").expect("read").count();
    assert!(commands >= 43, "{commands} commands\n{camera}\n{policy}");
}
