# Closed loop: the imitation policy drives the simulated car.
#   gazeflow run examples/closed-loop.yaml
# The camera source's `command` input takes the policy's commands instead of the expert's (the
# expert keeps publishing what it would have done, on camera/expert, for comparison). The
# policy marks each frame with the driver's attention points from the gaze projector, as it was
# trained (models/policy-small.bpk: Agent+Att, recorded marks; models/README.md).
#
# Lockstep pacing: frame N + 2 waits for the command of frame N (2 frames of actuation delay,
# enough for the projector, which hands out a frame's points after the next frame), and the
# policy takes every frame in order, so the drive is the same on a slow and a fast machine. A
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
      actuation_delay_frames: 2
      command_timeout_ms: 2000
    inputs:
      command: {source: policy/command, queue_size: 16}

  - id: projector
    path: gaze-projector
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
