//! Broken graph files: each gives the expected message at the expected line, and
//! `gazeflow check` exits 1 naming file, line and column.

mod common;

use common::*;
use std::time::Duration;

/// (graph text, expected text in the message, expected line)
const CASES: &[(&str, &str, usize)] = &[
    ("nodes:\n  - id: a\n    path: test-pattern\n   bad indent: 1\n", "YAML syntax error", 4),
    ("nodes:\n  - id: a\n    path: test-pattern\n    restrat: always\n", "unknown key `restrat` in a node", 4),
    ("nodes:\n  - id: a\n    path: test-pattern\n  - id: a\n    path: frame-check\n    inputs: {frame: a/frame}\n", "duplicate node id `a`", 4),
    ("nodes:\n  - id: cam\n    path: test-pattern\n  - id: chk\n    path: frame-check\n    inputs:\n      frame: camera/frame\n", "there is no node `camera`", 7),
    ("nodes:\n  - id: cam\n    path: test-pattern\n  - id: chk\n    path: frame-check\n    inputs:\n      frame: cam/image\n", "has no output `image`", 7),
    ("nodes:\n  - id: t\n    path: frame-check\n    inputs:\n      frame: gazeflow/timer/hz/30\n", "type mismatch: input `frame` of node `t` takes `frame`", 5),
    ("nodes:\n  - id: cam\n    path: test-pattern\n    machine: workstation\n", "unknown machine `workstation`", 4),
    ("machines:\n  car: {listen: tcp/0.0.0.0:7447}\nnodes:\n  - id: cam\n    path: test-pattern\n    machine: cra\n", "did you mean `car`?", 6),
    ("nodes:\n  - id: cam\n    path: test-pattern\n    args: --fps 30\n", "`args` must be a list, not a shell string", 4),
    ("nodes:\n  - id: cam\n    path: test-pattern\n    params: {fsp: 30}\n", "has no param `fsp`", 4),
    ("nodes:\n  - id: cam\n    path: test-pattern\n    params:\n      fps: fast\n", "param `fps` of node `cam` must be float", 5),
    ("nodes:\n  - id: cam\n    path: test-pattern\n  - id: chk\n    path: frame-check\n    inputs:\n      frame: {source: cam/frame, queue_size: 0}\n", "`queue_size` must be at least 1", 7),
    ("nodes:\n  - id: cam\n    path: test-pattern\n  - id: chk\n    path: frame-check\n    inputs:\n      frame: {source: cam/frame, policy: newest}\n", "unknown queue policy `newest`", 7),
    ("nodes:\n  - id: cam\n    path: test-pattern\n    restart: sometimes\n", "unknown restart policy `sometimes`", 4),
    ("nodes:\n  - id: cam/1\n    path: test-pattern\n", "may only use letters, digits", 2),
    ("nodes:\n  - id: cam\n    path: no-such-node-anywhere\n", "`no-such-node-anywhere` not found", 3),
    ("nodes:\n  - id: chk\n    path: frame-check\n", "needs input `frame`", 2),
    ("nodes:\n  - id: t\n    path: test-pattern\n    inputs:\n      tick: gazeflow/timer/parsecs/3\n", "unknown timer unit `parsecs`", 5),
    ("name: x\nname: y\nnodes: []\n", "duplicate key `name`", 2),
    ("nodes:\n  - id: cam\n    path: test-pattern\n    outputs: [frame, depth]\n", "has no output `depth`", 4),
    ("nodes:\n  - id: cam\n    path: test-pattern\n    cpus: [zero]\n", "`cpus` takes CPU numbers", 4),
    ("name: my-graph\nnodes:\n  - id: cam\n    path: test-pattern\n", "graph name `my-graph` must be", 1),
    ("machines:\n  car: {listen: tcp/0.0.0.0:7447}\n  ws: {connect: tcp/10.0.0.1:7447}\nnodes:\n  - id: cam\n    path: test-pattern\n  - id: chk\n    path: frame-check\n    machine: ws\n    inputs:\n      frame: {source: cam/frame, codec: h264}\n", "unknown codec `h264`", 11),
    ("machines:\n  car: {listen: tcp/0.0.0.0:7447}\n  ws: {connect: tcp/10.0.0.1:7447}\nnodes:\n  - id: cam\n    path: test-pattern\n  - id: chk\n    path: frame-check\n    machine: ws\n    inputs:\n      frame: {source: cam/frame, codec: jpeg, quality: 0}\n", "`quality` must be 1-100 for jpeg, found 0", 11),
    ("machines:\n  car: {listen: tcp/0.0.0.0:7447}\n  ws: {connect: tcp/10.0.0.1:7447}\nnodes:\n  - id: cam\n    path: test-pattern\n  - id: chk\n    path: frame-check\n    machine: ws\n    inputs:\n      frame: {source: cam/frame, codec: lz4, quality: 3}\n", "`quality` only applies to jpeg and zstd", 11),
    ("machines:\n  car: {listen: tcp/0.0.0.0:7447}\n  ws: {connect: tcp/10.0.0.1:7447}\nnodes:\n  - id: cam\n    path: test-pattern\n  - id: chk\n    path: frame-check\n    machine: ws\n    inputs:\n      frame: {source: cam/frame, reliability: sometimes}\n", "unknown reliability `sometimes`", 11),
    ("machines:\n  car: {listen: udp/0.0.0.0:7447}\nnodes:\n  - id: cam\n    path: test-pattern\n", "tcp and tls only", 2),
    ("machines:\n  car: {listen: tls/0.0.0.0:7447}\nnodes:\n  - id: cam\n    path: test-pattern\n", "has no `tls: {ca, cert, key}`", 2),
    ("machines:\n  car: {listen: tcp/0.0.0.0:7447}\n  ws: {listen: tcp/0.0.0.0:7448}\nnodes:\n  - id: cam\n    path: test-pattern\n  - id: chk\n    path: frame-check\n    machine: ws\n    inputs: {frame: cam/frame}\n", "neither connects to the other", 2),
    ("name: a_very_long_graph_nam\nmachines:\n  car: {listen: tcp/0.0.0.0:7447}\nnodes:\n  - id: cam\n    path: test-pattern\n", "in shared memory", 3),
    ("machines:\n  car: {listen: tcp/0.0.0.0:7447}\n  ws: {connect: tcp/10.0.0.1:7447}\nnodes:\n  - id: cam\n    path: test-pattern\n  - id: chk\n    path: frame-check\n    machine: ws\n    inputs: {frame: {source: cam/frame, codec: jpeg}}\n  - id: chk2\n    path: frame-check\n    machine: ws\n    inputs: {frame: {source: cam/frame, codec: png}}\n", "with different codecs", 10),
];

fn diagnostics(text: &str) -> Vec<gazeflow_graph::Diagnostic> {
    let base = workspace().join("case.yaml");
    let loaded = gazeflow_graph::load_texts(&base, &[("case.yaml".into(), text.into())], &[]);
    let mut diags = loaded.diagnostics.clone();
    if let (Some(graph), false) = (&loaded.graph, loaded.has_errors()) {
        let (_, more) = gazeflow_graph::check::check(graph, Some(&workspace()));
        diags.extend(more);
    }
    diags
}

#[test]
fn every_broken_graph_names_the_problem_and_its_line() {
    for (text, expected, line) in CASES {
        let diags = diagnostics(text);
        let hit = diags.iter().find(|d| {
            d.is_error() && d.message.contains(expected)
                || d.help.as_deref().is_some_and(|h| h.contains(expected))
        });
        let Some(d) = hit else {
            panic!("expected an error containing {expected:?} for\n{text}\ngot: {diags:#?}");
        };
        assert_eq!(d.loc.line, *line, "wrong line for {expected:?}: {d:?}");
    }
}

#[test]
fn valid_graph_has_no_findings() {
    let text = "nodes:\n  - id: cam\n    path: test-pattern\n    params: {fps: 10, frames: 3}\n  - id: chk\n    path: frame-check\n    inputs:\n      frame: {source: cam/frame, queue_size: 2, policy: block}\n";
    assert!(diagnostics(text).is_empty(), "{:?}", diagnostics(text));
}

#[test]
fn check_command_exits_1_and_points_at_file_line_column() {
    let dir = TestDir::new("check-cli");
    let file = dir.write(
        "broken.yaml",
        "nodes:\n  - id: cam\n    path: test-pattern\n    restrat: always\n",
    );
    let out = run_with_timeout(
        gazeflow(&dir.path, &["check", file.to_str().expect("utf8")]),
        Duration::from_secs(30),
    );
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));
    let t = text(&out);
    assert!(t.contains("broken.yaml:4:5"), "{t}");
    assert!(t.contains("did you mean `restart`?"), "{t}");
}

#[test]
fn overlays_and_set_swap_and_override_by_node_id() {
    let dir = TestDir::new("overlay");
    let base = dir.write(
        "base.yaml",
        "nodes:\n  - id: cam\n    path: test-pattern\n    params: {fps: 10, width: 64}\n",
    );
    let over = dir.write("exp.yaml", "nodes:\n  - id: cam\n    params: {fps: 20}\n  - id: chk\n    path: frame-check\n    inputs: {frame: cam/frame}\n");
    let loaded = gazeflow_graph::load(&base, &[over], &["cam.params.width=128".into()]);
    assert!(!loaded.has_errors(), "{}", loaded.render());
    let g = loaded.graph.expect("graph");
    let cam = g.node("cam").expect("cam");
    assert_eq!(cam.params["fps"], 20);
    assert_eq!(cam.params["width"], 128);
    assert_eq!(cam.path, "test-pattern");
    assert!(g.node("chk").is_some());
    let bad = gazeflow_graph::load(&base, &[], &["nope.params.fps=1".into()]);
    assert!(bad.render().contains("no node `nope`"), "{}", bad.render());
}

#[test]
fn graph_command_draws_machines_as_clusters() {
    let dir = TestDir::new("graph-cli");
    let file = dir.write("g.yaml", "machines:\n  car: {listen: tcp/0.0.0.0:7447}\nnodes:\n  - id: cam\n    path: test-pattern\n    machine: car\n  - id: chk\n    path: frame-check\n    inputs: {frame: cam/frame}\n");
    let out = run_with_timeout(
        gazeflow(
            &dir.path,
            &["graph", file.to_str().expect("utf8"), "--format", "dot"],
        ),
        Duration::from_secs(30),
    );
    let t = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{}", text(&out));
    assert!(t.contains("subgraph \"cluster_car\""), "{t}");
    assert!(t.contains("\"cam\" -> \"chk\""), "{t}");
    let out = run_with_timeout(
        gazeflow(&dir.path, &["graph", file.to_str().expect("utf8")]),
        Duration::from_secs(30),
    );
    assert!(String::from_utf8_lossy(&out.stdout).starts_with("flowchart LR"));
}
