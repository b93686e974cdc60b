# Closed loop: the imitation policy drives the simulated car.
#   gazeflow run examples/closed-loop.yaml
# The camera source's `command` input takes the policy's commands instead of the expert's (the
# expert keeps publishing what it would have done, on camera/expert, for comparison). The
# policy marks each frame with the driver's attention points from the gaze projector, as it was
# trained (models/policy-small.bpk: Agent+Att, recorded marks, four DAgger rounds;
# models/README.md).
#
# Lockstep pacing: frame N + 3 waits for the command of frame N (3 frames of actuation delay),
# and the projector hands out a frame's points at the latest when two newer frames have come
# (`max_wait_frames: 2`; in lockstep no later frame comes before the command, so a frame whose
# registration failed must not wait for a later one). The policy takes every frame in order,
# so the drive is the same on a slow and a fast machine. A
# policy that stops answering makes the car brake to a stop; the camera's log counts it and
# gives the distance driven along the centre line, the laps and the off-track events.
name: closed_loop
nodes:
  - id: camera
    path: camera-source
    params:
      backend: sim
      seed: 7
      frames: 900           # 30 s of simulated driving
      pace: lockstep
      actuation_delay_frames: 3
      command_timeout_ms: 2000
    inputs:
      command: {source: policy/command, queue_size: 16}

  - id: projector
    path: gaze-projector
    params:
      max_wait_frames: 2
    inputs:
      frame: {source: camera/frame, queue_size: 8}
      scene: {source: camera/scene, queue_size: 8}
      gaze: camera/gaze

  - id: policy
    path: policy
    params:
      model: models/policy-small.bpk
      every_frame: true
      points_wait_ms: 2000
    env:
      RAYON_NUM_THREADS: "1"
    inputs:
      frame: {source: camera/frame, queue_size: 8}
      points: {source: projector/points, queue_size: 64}

  - id: log
    path: logger
    inputs:
      frame: {source: camera/frame, queue_size: 64}
      points: {source: projector/points, queue_size: 64}
      command: {source: policy/command, queue_size: 64}
      expert: {source: camera/expert, queue_size: 64}
