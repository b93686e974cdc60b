# The default graph: `cargo run --release -- run dataflow.yaml`.
#
# Until the camera simulator lands (see README, "Status"), the default graph drives the
# runtime end to end with the test-pattern camera at the paper's 848x480 / 30 FPS for one
# minute, verified byte by byte by frame-check. It ends by itself.
name: gazeflow
nodes:
  - id: camera
    path: test-pattern
    params:
      width: 848
      height: 480
      fps: 30
      frames: 1800          # one minute at 30 FPS, then the graph ends by itself
    restart: on-failure

  - id: check
    path: frame-check
    inputs:
      frame: {source: camera/frame, queue_size: 4, policy: drop_oldest}
    params:
      width: 848
      height: 480
