description: Test-pattern camera. Emits frames whose every byte is known, to verify a pipeline end to end.
inputs:
  tick: {type: tick, optional: true, doc: "when wired, one frame per tick instead of the fps param"}
outputs:
  frame: {type: frame, doc: camera frame with the gazeflow test pattern}
params:
  width: {type: int, default: 848, doc: frame width in pixels}
  height: {type: int, default: 480, doc: frame height in pixels}
  encoding: {type: string, values: [rgb8, bgr8, mono8, mono16], default: rgb8, doc: "rgb8, bgr8, mono8 or mono16"}
  fps: {type: float, default: 30, doc: "frames per second without a tick input; 0 = as fast as readers accept"}
  frames: {type: int, default: 0, doc: "frames to send before finishing; 0 = run until stopped"}
