description: >-
  Camera source. Publishes camera frames from the built-in simulator (default), an image
  directory, a video file or an MCAP recording (replay); the simulator also publishes the eye tracker, the glasses'
  scene view, obstacle labels and the expert's drive commands, with ground truth.
inputs:
  command: {type: drive_command, optional: true, doc: "sim: closed loop: the car follows these commands (a policy's, by the lineage of the frame they were made from) instead of the expert, who keeps publishing on `expert`"}
outputs:
  frame: {type: frame, doc: "car camera frame, rgb8"}
  scene: {type: frame, optional: true, doc: "sim: the eye-tracking glasses' scene view (the monitor showing the car stream), rgb8; its own capture time and scene-frame number (the glasses are a camera of their own)"}
  gaze: {type: gaze_points, optional: true, doc: "sim: one eye-tracker sample in scene pixels (empty list during a blink); lineage = the car frame on the monitor"}
  gaze_truth: {type: gaze_points, optional: true, doc: "sim: the same sample in car-frame pixels, exact (may lie outside the frame); lineage as gaze"}
  labels: {type: detections, optional: true, doc: "sim: exact boxes of the visible obstacles (class 0 box, 1 car; score 1); lineage = the frame"}
  expert: {type: drive_command, optional: true, doc: "sim: the expert driver's steering and speed at this frame; lineage = the frame"}
params:
  backend: {type: string, values: [sim, images, video, mcap, v4l2, ros], default: sim, doc: "sim, images (a directory of PNG/JPEG files, sorted by name), video (H.264 in .mp4/.mkv), mcap (replay a gazeflow recording), v4l2 (a live camera; build with the feature camera-source/v4l2) or ros (a ROS 1 image topic, e.g. the car's camera driver; feature camera-source/ros)"}
  path: {type: string, default: "", doc: "images: the directory; video: the file; mcap: the recording; v4l2: the device (default /dev/video0); ros: the topic (default /camera/image_raw; a name ending in /compressed is read as sensor_msgs/CompressedImage, any other as sensor_msgs/Image: rgb8, bgr8 or mono8)"}
  topic_prefix: {type: string, default: "", doc: "mcap: the recorded node whose topics to replay (NODE/frame, NODE/gaze, ...); default: the only node with a frame topic"}
  frames: {type: int, default: 0, doc: "car frames to publish before finishing; 0 = all (images, video) or forever (sim, v4l2, ros)"}
  pace: {type: string, values: [realtime, fast, lockstep], default: realtime, doc: "realtime (the source's own rate), fast (as fast as readers accept, for building data sets; sim and video capture times stay simulated or presentation time from the start) or lockstep (sim in closed loop: frame N + actuation_delay_frames waits for the command of frame N, so a drive is the same on any machine)"}
  fps: {type: float, default: 30, doc: "sim, images and v4l2: frames per second"}
  seed: {type: int, default: 1, doc: "sim: seed of track, obstacles, lighting, head motion and eyes; the same seed gives byte-identical output"}
  width: {type: int, default: 848, doc: "sim and v4l2: car camera width"}
  height: {type: int, default: 480, doc: "sim and v4l2: car camera height"}
  gaze_hz: {type: float, default: 60, doc: "sim: eye-tracker rate"}
  scene_width: {type: int, default: 960, doc: "sim: scene camera width"}
  scene_height: {type: int, default: 540, doc: "sim: scene camera height"}
  scene_fps: {type: float, default: 30, doc: "sim: scene camera rate"}
  boxes: {type: int, default: 5, doc: "sim: cardboard boxes on the track"}
  cars: {type: int, default: 2, doc: "sim: other cars driving the track"}
  brightness: {type: float, default: 1.0, doc: "sim: exposure gain"}
  tint: {type: list, default: [1.0, 1.0, 1.0], doc: "sim: red, green, blue gains on top of brightness"}
  lighting_jitter: {type: float, default: 0.15, doc: "sim: random lighting variation per drive (fraction)"}
  master_uri: {type: string, default: "", doc: "ros: the ROS master, http://HOST:PORT; empty = ROS_MASTER_URI, then http://localhost:11311"}
  fourcc: {type: string, values: [YUYV, MJPG], default: YUYV, doc: "v4l2: the pixel format to capture, YUYV or MJPG (both converted to rgb8 in the loaned frame)"}
  actuation_delay_frames: {type: int, default: 2, doc: "sim, closed loop: the command of frame N takes effect at frame N + this (the car brakes before the first); covers the lag of nodes between camera and policy (the gaze projector hands a frame's points out after the next frame)"}
  command_timeout_ms: {type: float, default: 500.0, doc: "sim, closed loop: with no new command for this long (lockstep: while waiting for one), the car brakes to a stop; each stop is counted"}
