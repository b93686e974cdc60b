description: Verifying sink. Checks frames against the test pattern, their size, order and rate, counts gaps and latency, and fails on corruption.
inputs:
  frame: {type: frame, doc: frames to verify}
outputs: {}
params:
  check_content: {type: bool, default: true, doc: compare every byte with the test pattern}
  expect_frames: {type: int, default: 0, doc: "exit with an error unless exactly this many frames arrived; 0 = any"}
  width: {type: int, default: 0, doc: "expected width; 0 = any"}
  height: {type: int, default: 0, doc: "expected height; 0 = any"}
  min_fps: {type: float, default: 0.0, doc: "exit with an error if frames arrived slower than this (first to last arrival); 0 = any"}
  report: {type: string, default: "", doc: "write a JSON summary to this file at the end"}
  pattern_sequence: {type: string, values: [own, source], default: own, doc: "which number the pattern is checked against: own (the frame's sequence) or source (its source frame's, after a relay)"}
  digests: {type: bool, default: false, doc: "add each frame's source sequence, capture time and xxh3-64 payload digest to the report (compare runs byte for byte)"}
  arrivals: {type: bool, default: false, doc: "add each frame's send time (publish_ns) and arrival time to the report, to line up with the bridges' stage stamps (GAZEFLOW_BRIDGE_STAMPS)"}
