# The default graph: `cargo run --release -- run dataflow.yaml`.
#
# One simulated drive of a minute on the built-in simulator (a procedural indoor track with
# boxes and other cars, an expert driver, and a human driver's eyes behind eye-tracking
# glasses), in real time at the paper's 848x480 / 30 FPS. It ends by itself.
#
# The gaze path is the paper's: the glasses' scene view and their gaze (in scene pixels) go to
# the gaze projector, which registers each scene frame to the car frame on screen and publishes
# per car frame the gaze in car pixels; the heatmap aggregator turns that into attention maps.
# Beside it, attention-inference predicts the map from the car frame alone with the shipped
# small model (models/attention-small.bpk, trained on simulator drives: models/README.md); on a
# CPU it runs slower than the camera and skips to the newest frame. The detector finds the
# track's boxes and cars with the shipped small Att-YOLOv7 (models/detector-small.bpk): each
# frame together with the attention map predicted for that same frame, paired by lineage.
# The logger records the drive to recordings/<UTC time>.mcap (open it in Foxglove, or
# `gazeflow mcap info FILE`), with the simulator's exact gaze (`gaze_truth`) beside the
# projected one for checking.
#
# Machines: `gazeflow run dataflow.yaml` runs every node here. To run the attention model on a
# workstation, give the attention node `machine: workstation` (one line), set the car's address
# below, and start `gazeflow run dataflow.yaml --machine car` on the car and
# `gazeflow run dataflow.yaml --machine workstation` on the workstation (docs/remote.md). The
# codecs below apply only to edges that cross machines.
name: gazeflow
machines:
  car:                               # the first machine is home to nodes without `machine:`
    listen: tcp/0.0.0.0:7447
  workstation:
    connect: tcp/192.168.1.10:7447   # the car's address
nodes:
  - id: camera
    path: camera-source
    params:
      backend: sim
      seed: 1
      frames: 1800          # one minute at 30 FPS, then the graph ends by itself
    restart: on-failure

  - id: projector
    path: gaze-projector
    inputs:
      frame: {source: camera/frame, queue_size: 8}
      scene: {source: camera/scene, queue_size: 8}
      gaze: camera/gaze     # tiny messages: an unset queue holds 256 of them (sized by bytes)

  - id: heatmap
    path: heatmap-aggregator
    inputs:
      gaze: projector/points   # bursts when the projector flushes a backlog: 256 deep

  - id: attention
    path: attention-inference       # attention without a human: the trained small model
    params:
      model: models/attention-small.bpk   # relative to where `gazeflow run` starts (the repo root)
    env:
      RAYON_NUM_THREADS: "1"    # leave the other core of a 2-core machine to camera and projector
    inputs:
      # newest frame wins; JPEG when the model runs on the workstation (Wi-Fi)
      frame: {source: camera/frame, queue_size: 2, policy: drop_oldest, codec: jpeg, quality: 90}

  - id: detector
    path: detector                  # obstacles, with the predicted map as a 4th channel
    params:
      model: models/detector-small.bpk
      attention_wait_ms: 1500   # a debug build's attention model on one core takes up to ~800 ms
    env:
      RAYON_NUM_THREADS: "1"
    inputs:
      frame: {source: camera/frame, queue_size: 8}       # frames wait here for their maps
      attention: {source: attention/attention, queue_size: 4}

  - id: check
    path: frame-check
    inputs:
      frame: {source: camera/frame, queue_size: 4, policy: drop_oldest}
    params:
      check_content: false  # simulator frames are not the test pattern: check size and order, report the rate
      width: 848
      height: 480
      # min_fps: 25         # fail the run if frames came slower (a debug build on 2 cores gives about 16)

  - id: log
    path: logger
    # With no `inputs` the logger records every output. Here the glasses' scene view is left
    # out: it is the largest stream (1.5 MB a frame), and the maps it gave are recorded.
    inputs:
      frame: camera/frame
      gaze: camera/gaze
      gaze_truth: camera/gaze_truth
      points: projector/points
      labels: camera/labels
      expert: camera/expert
      attention: heatmap/attention
      predicted: {source: attention/attention, codec: png}   # lossless mono8 map, when remote
      detections: detector/detections   # Foxglove image annotations over camera/frame

  - id: live
    path: foxglove-bridge           # the graph live in Foxglove: Open connection, ws://127.0.0.1:8765
    # With no `inputs` it serves every output; nothing is copied until a client subscribes.
    params:
      address: 127.0.0.1:8765       # loopback; 0.0.0.0:8765 to watch from another machine
