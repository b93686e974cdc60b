description: >-
  Gaze projector. Maps eye-tracker gaze from the glasses' scene-camera pixels into the car
  camera's pixels: registers every scene frame to the car frame on screen at that time (FAST +
  BRIEF features, RANSAC homography, smoothed over time) or uses a fixed calibrated homography,
  and publishes per car frame the gaze points that fall inside it.
inputs:
  frame: {type: frame, doc: "car camera frames (rgb8 or bgr8), the frames the driver watches"}
  scene: {type: frame, optional: true, doc: "the glasses' scene-camera frames, each with its own capture time (needed unless mode is fixed)"}
  gaze: {type: gaze_points, optional: true, doc: "eye-tracker samples in scene-camera pixels, each with its own time stamp on the car frames' clock; an empty message says the tracker is alive (blink). Not needed with gaze_file or run_file"}
outputs:
  points: {type: gaze_points, doc: "per car frame, the gaze inside it in car pixels (empty = no fixation on screen); lineage = that car frame"}
params:
  mode: {type: string, values: [register, fixed], default: register, doc: "register (per scene frame) or fixed (one homography from `calibration`)"}
  calibration: {type: string, default: "", doc: "fixed mode: JSON file with scene_to_car (as printed by `gazeflow gaze register --json`)"}
  display_latency_ms: {type: float, default: 0.0, doc: "time from a car frame's capture to it being on the driver's screen"}
  smoothing: {type: float, default: 0.3, doc: "homography smoothing, 0 (none) to 0.95 (heavy); a constant-velocity filter over the screen corners"}
  extrapolate_ms: {type: float, default: 40.0, doc: "gaze up to this long after the newest registered scene frame is mapped by extrapolating the screen's motion, so a car frame's points go out about a frame earlier; 0 = wait for the next scene frame"}
  max_wait_frames: {type: int, default: 30, doc: "a car frame's points go out at the latest when this many newer frames have arrived (a backlog)"}
  stall_ms: {type: float, default: 250.0, doc: "when no gaze (or, registering, no scene frame) has arrived for this long while car frames do, frames go out without waiting for it"}
  min_inliers: {type: int, default: 24, doc: "fewer RANSAC inliers than this and the scene frame is not registered"}
  max_rms_px: {type: float, default: 2.0, doc: "inlier RMS error (car pixels) above which the scene frame is not registered"}
  report_secs: {type: float, default: 10.0, doc: "seconds between summary lines in the log (0 = only at the end)"}
  gaze_file: {type: string, default: "", doc: "a VPS 19 .tsv export to replay instead of the gaze input, on the scene video's clock (see sync_*)"}
  run_file: {type: string, default: "", doc: "a run.yaml as in the paper's recordings: its vps.data is the gaze file and its first sync pair aligns the clocks"}
  sync_car_frame: {type: int, default: -1, doc: "car-video frame showing the same instant as sync_scene_frame (overrides run_file; -1 = from run_file, or 0)"}
  sync_scene_frame: {type: int, default: -1, doc: "scene-video frame of that instant"}
  sync_offset_ms: {type: float, default: 0.0, doc: "added to the car-minus-scene clock offset (a sync pair is only exact to a frame)"}
  car_fps: {type: float, default: 30.0, doc: "car video's nominal rate, to turn frame numbers into times"}
  scene_fps: {type: float, default: 30.0, doc: "scene video's nominal rate"}
