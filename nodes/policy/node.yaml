description: >-
  Imitation policy. Drives the car from the camera: each frame (with its attention points drawn
  into it as marks, for an Agent+Att model) becomes a steering and speed command with the
  frame's lineage, clamped to the car's limits. Points are paired with their own frame by
  lineage; a frame whose points do not come in time is skipped and counted. Newest frame first:
  when slower than the camera it skips ahead instead of queueing latency.
inputs:
  frame: {type: frame, doc: "camera frames, rgb8"}
  points: {type: gaze_points, optional: true, doc: "the attention points of each frame (the gaze projector's output), with the frame's lineage; needed by a model trained with marks"}
outputs:
  command: {type: drive_command, doc: "steering (rad, positive left) and speed (m/s), one per processed frame, with the frame's lineage"}
params:
  model: {type: string, doc: "checkpoint NAME.bpk with NAME.json beside it, as `gazeflow train policy` writes"}
  backend: {type: string, values: [flex, wgpu], default: flex, doc: "flex (CPU) or wgpu (GPU; built with GAZEFLOW_FEATURES=gazeflow-attention/wgpu)"}
  max_steering_rad: {type: float, default: 0.46, doc: "steering is clamped to plus or minus this (the F1TENTH car's limit)"}
  max_speed_mps: {type: float, default: 3.0, doc: "speed is clamped to 0..this"}
  points_wait_ms: {type: float, default: 500.0, doc: "how long a frame waits for its attention points before it is skipped"}
  every_frame: {type: bool, default: false, doc: "process every frame in order instead of skipping to the newest: for a lockstep closed loop (camera-source pace lockstep), where it makes a drive reproducible"}
  report_secs: {type: float, default: 10.0, doc: "seconds between rate and latency lines in the log (0 = only at the end)"}
