# A Python node between two Rust nodes: test-pattern -> pattern_relay.py -> frame-check.
# Run from this folder: GAZEFLOW_WORKSPACE=/work/main gazeflow run relay.yaml --no-build
name: py_relay
nodes:
  - id: cam
    path: test-pattern
    params: {frames: 300, fps: 0, width: 320, height: 240}
  - id: relay
    path: ./pattern_relay.py
    inputs:
      frame: {source: cam/frame, queue_size: 4, policy: block}
  - id: check
    path: frame-check
    params: {expect_frames: 300}
    inputs:
      frame: {source: relay/frame, queue_size: 4, policy: block}
