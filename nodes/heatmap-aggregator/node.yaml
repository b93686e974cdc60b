description: Heatmap aggregator. Turns focus points per camera frame into the paper's attention map (Gaussians with exponential decay), mono8 at camera resolution.
inputs:
  gaze: {type: gaze_points, doc: "focus points in camera pixels, one message per camera frame (empty = no fixation)"}
outputs:
  attention: {type: attention_map, doc: "mono8 attention map, one per gaze message, with that message's lineage"}
params:
  width: {type: int, default: 848, doc: map width in pixels (the camera's)}
  height: {type: int, default: 480, doc: map height in pixels (the camera's)}
  sigma_px: {type: float, default: 24.0, doc: Gaussian standard deviation in pixels}
  decay: {type: float, default: 0.17, doc: "decay rate r of y_t = max(h_t, (1 - r) y_{t-1}); 0 keeps everything, 1 only the current frame"}
