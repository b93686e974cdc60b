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
    ("nodes:\n  - id: cam\n    path: test-pattern\n  - id: chk\n    path: frame-check\n    inputs:\n      frame: {source: cam/frame, queue_size: 0}\n", "`queue_size` must be 1 to 1024, found 0", 7),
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
    ("nodes:\n  - id: cam\n    path: test-pattern\n  - id: chk\n    path: frame-check\n    inputs:\n      frame: {source: cam/frame, queue_size: 2147483648}\n", "`queue_size` must be 1 to 1024, found 2147483648", 7),
    ("nodes:\n  - id: t\n    path: test-pattern\n    inputs:\n      tick: gazeflow/timer/nanos/0.1\n", "outside 10 us to 24 h", 5),
    ("nodes:\n  - id: t\n    path: test-pattern\n    inputs:\n      tick: gazeflow/timer/hz/1e-300\n", "outside 10 us to 24 h", 5),
    ("nodes:\n  - id: t\n    path: test-pattern\n    inputs:\n      tick: gazeflow/timer/millis/1e308\n", "outside 10 us to 24 h", 5),
    ("nodes:\n  - id: cam\n    path: ''\n", "node `cam` has an empty `path`", 3),
    ("nodes:\n  - id: cam\n    path: test-pattern\n    params:\n      encoding: rgb9\n", "param `encoding` of node `cam` cannot be `rgb9`", 5),
    ("nodes:\n  - id: cam\n    path: test-pattern\n    params:\n      encoding: rgb9\n", "did you mean `rgb8`?", 5),
    ("nodes:\n  - id: cam\n    path: test-pattern\n---\nnodes:\n  - id: chk\n    path: frame-check\n", "a second YAML document starts here", 4),
    ("nodes:\n  - id: cam\n    path: test-pattern\n    restart: {policy: always, max_restarts: 99999999999}\n", "`max_restarts` must be 0 to 1000000", 4),
    ("nodes:\n  - id: cam\n    path: test-pattern\n  - id: a\n    path: frame-check\n    inputs:\n      frame: {source: cam/frame, policy: block}\n  - id: b\n    path: frame-check\n    inputs:\n      frame: {source: cam/frame, policy: drop_oldest}\n", "reads `cam/frame` with policy `drop_oldest`, but input `frame` of node `a` reads it with `block`", 11),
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
        // Only errors count: a warning whose help text happened to match must not pass a case.
        let hit = diags.iter().find(|d| {
            d.is_error()
                && (d.message.contains(expected)
                    || d.help.as_deref().is_some_and(|h| h.contains(expected)))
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

#[test]
fn files_that_are_not_plain_utf8_lf_are_located() {
    let dir = TestDir::new("check-bytes");
    // Invalid UTF-8 on line 3, byte 12.
    let out = check_bytes(
        &dir,
        "latin1.yaml",
        b"nodes:\n  - id: cam\n    path: t\xffest-pattern\n",
    );
    let t = text(&out);
    assert_eq!(out.status.code(), Some(1), "{t}");
    assert!(t.contains("latin1.yaml:3:12"), "{t}");
    assert!(t.contains("not valid UTF-8: byte 12 of line 3"), "{t}");
    // CR-only line endings: the error names the line and quotes it.
    let out = check_bytes(
        &dir,
        "cr.yaml",
        b"nodes:\r  - id: cam\r    path: test-pattern\r    restrat: always\r",
    );
    let t = text(&out);
    assert!(t.contains("cr.yaml:4:5"), "{t}");
    assert!(t.contains("4 |     restrat: always"), "{t}");
    // An error inside an overlay is totalled under the overlay's own name.
    let base = dir.write("base.yaml", "nodes:\n  - id: cam\n    path: test-pattern\n");
    let over = dir.write("over.yaml", "nodes:\n  - id: cam\n    restrat: always\n");
    let out = run_with_timeout(
        gazeflow(
            &dir.path,
            &[
                "check",
                base.to_str().expect("utf8"),
                "-f",
                over.to_str().expect("utf8"),
            ],
        ),
        Duration::from_secs(60),
    );
    let t = text(&out);
    assert!(t.contains("over.yaml: 1 error(s)"), "{t}");
    assert!(!t.contains("base.yaml: 1 error(s)"), "{t}");
}

/// `gazeflow check` of a file holding exactly `bytes`.
fn check_bytes(dir: &TestDir, name: &str, bytes: &[u8]) -> std::process::Output {
    let file = dir.path.join(name);
    std::fs::write(&file, bytes).expect("write");
    run_with_timeout(
        gazeflow(&dir.path, &["check", file.to_str().expect("utf8")]),
        Duration::from_secs(60),
    )
}

/// A few hundred mutants of the default graph: no panic, no hang, every finding located.
#[test]
fn mutants_of_the_default_graph_never_panic_hang_or_lose_their_place() {
    let original =
        std::fs::read_to_string(workspace().join("dataflow.yaml")).expect("dataflow.yaml");
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let mut errors = 0;
        for i in 0..400u64 {
            let text = mutate(&original, i);
            let diags = diagnostics(&text);
            for d in &diags {
                assert!(d.loc.line >= 1, "mutant {i}: unlocated {d:?}\n{text}");
            }
            errors += usize::from(diags.iter().any(|d| d.is_error()));
        }
        let _ = tx.send(errors);
    });
    let errors = rx
        .recv_timeout(Duration::from_secs(240))
        .expect("the mutants finished (no panic, no hang)");
    assert!(
        errors > 50,
        "most mutants should be broken, found only {errors}"
    );
}

/// Mutant `i` of `text`: one seeded edit (delete, duplicate or swap a line, cut or insert a
/// character, or a huge or odd number).
fn mutate(text: &str, i: u64) -> String {
    let r = |k: u64| xxhash_rust::xxh3::xxh3_64_with_seed(&k.to_le_bytes(), i);
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let n = lines.len() as u64;
    let at = (r(1) % n) as usize;
    match r(0) % 7 {
        0 => {
            lines.remove(at);
        }
        1 => lines.insert(at, lines[at].clone()),
        2 => lines.swap(at, (r(2) % n) as usize),
        3 => {
            let l = &mut lines[at];
            if !l.is_empty() {
                let c = (r(3) % l.len() as u64) as usize;
                if l.is_char_boundary(c) && l.is_char_boundary(c + 1) {
                    l.remove(c);
                }
            }
        }
        4 => {
            let l = &mut lines[at];
            let chars = [
                ':', '{', '}', '[', '-', ' ', '\'', '"', '#', '\t', '&', '*', '!', '%',
            ];
            let c = chars[(r(4) % chars.len() as u64) as usize];
            let p = (r(5) % (l.len() as u64 + 1)) as usize;
            if l.is_char_boundary(p) {
                l.insert(p, c);
            }
        }
        5 => {
            let nums = [
                "99999999999999999999",
                "-1",
                "0",
                "1e308",
                "nan",
                "0.1",
                "2147483648",
            ];
            let v = nums[(r(6) % nums.len() as u64) as usize];
            let l = &mut lines[at];
            if let Some(p) = l.find(|c: char| c.is_ascii_digit()) {
                let end = l[p..]
                    .find(|c: char| !c.is_ascii_digit())
                    .map_or(l.len(), |e| p + e);
                l.replace_range(p..end, v);
            } else {
                l.push_str(&format!(" {v}"));
            }
        }
        _ => lines.insert(at, "---".into()),
    }
    lines.join("\n") + "\n"
}

#[test]
fn unset_queues_are_sized_by_their_kind_and_recorders_take_the_output_policy() {
    let text = "nodes:\n  - id: cam\n    path: camera-source\n  - id: proj\n    path: gaze-projector\n    inputs:\n      frame: {source: cam/frame, queue_size: 3}\n      scene: cam/scene\n      gaze: cam/gaze\n  - id: chk\n    path: frame-check\n    inputs:\n      frame: {source: cam/frame, queue_size: 2}\n  - id: log\n    path: logger\n".to_string();
    let base = workspace().join("case.yaml");
    let loaded = gazeflow_graph::load_texts(&base, &[("case.yaml".into(), text)], &[]);
    let mut graph = loaded.graph.clone().expect("graph");
    let (manifests, diags) = gazeflow_graph::check::check(&graph, Some(&workspace()));
    assert!(!diags.iter().any(|d| d.is_error()), "{diags:?}");
    gazeflow_graph::check::wire_recorders(&mut graph, &manifests);
    gazeflow_graph::check::size_queues(&mut graph, &manifests);
    let q = |node: &str, input: &str| graph.node(node).expect("node").inputs[input].queue_size;
    assert_eq!(q("proj", "frame"), 3, "an explicit size stays");
    assert_eq!(q("proj", "scene"), 4, "frames: four by default");
    assert_eq!(
        q("proj", "gaze"),
        256,
        "gaze points: as many as the byte budget holds"
    );
    assert_eq!(
        q("log", "cam.frame"),
        16,
        "a recorder rides out a slow disk"
    );
    assert_eq!(q("log", "cam.gaze"), 256);
}
