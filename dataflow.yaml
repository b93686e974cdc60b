# The default graph: `cargo run --release -- run dataflow.yaml`.
#
# One simulated drive of a minute on the built-in simulator (a procedural indoor track with
# boxes and other cars, an expert driver, and a human driver's eyes behind eye-tracking
# glasses), in real time at the paper's 848x480 / 30 FPS. It ends by itself.
#
# Until the gaze projector lands (see README, "Status"), the simulator's exact gaze in
# car-camera pixels (`gaze_truth`) stands in for the projector's output. The logger records
# the drive to recordings/<UTC time>.mcap (open it in Foxglove, or `gazeflow mcap info FILE`).
name: gazeflow
nodes:
  - id: camera
    path: camera-source
    params:
      backend: sim
      seed: 1
      frames: 1800          # one minute at 30 FPS, then the graph ends by itself
    restart: on-failure

  - id: heatmap
    path: heatmap-aggregator
    inputs:
      gaze: {source: camera/gaze_truth, queue_size: 8}

  - id: check
    path: frame-check
    inputs:
      frame: {source: camera/frame, queue_size: 4, policy: drop_oldest}
    params:
      check_content: false  # simulator frames are not the test pattern: check size, order, rate
      width: 848
      height: 480

  - id: log
    path: logger
    # With no `inputs` the logger records every output. Here the glasses' scene view is left
    # out: it is the largest stream, and nobody else reads it, so the simulator does not even
    # render it.
    inputs:
      frame: camera/frame
      gaze: camera/gaze
      gaze_truth: camera/gaze_truth
      labels: camera/labels
      expert: camera/expert
      attention: heatmap/attention
