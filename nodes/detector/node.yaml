description: >-
  Obstacle detector. Finds the track's boxes and cars in each camera frame with the paper's
  YOLOv7-tiny; a 4-channel model (Att-YOLOv7) also takes the attention map of the same frame,
  paired by lineage (a frame whose map does not arrive in time is skipped and counted, never
  paired with another frame's map). Newest frame first: when slower than the camera it skips
  ahead instead of queueing latency.
inputs:
  frame: {type: frame, doc: "camera frames, rgb8"}
  attention: {type: attention_map, optional: true, doc: "the attention map of each frame (attention-inference or heatmap-aggregator), mono8 at the frame's size, with the frame's lineage; needed by a 4-channel model"}
outputs:
  detections: {type: detections, doc: "boxes in frame pixels with class (0 box, 1 car) and score; one list per processed frame (empty when nothing is found), with the frame's lineage"}
params:
  model: {type: string, doc: "checkpoint NAME.bpk with NAME.json beside it, as `gazeflow train detector` writes, or a reference (WongKinYiu/yolov7) state_dict as NAME.safetensors with the same NAME.json"}
  backend: {type: string, values: [flex, wgpu], default: flex, doc: "flex (CPU) or wgpu (GPU; built with GAZEFLOW_FEATURES=gazeflow-attention/wgpu)"}
  score_threshold: {type: float, default: 0.25, doc: "boxes scoring below this are dropped"}
  iou_threshold: {type: float, default: 0.45, doc: "non-maximum suppression: a box overlapping a better one of its class by more than this is dropped"}
  attention_wait_ms: {type: float, default: 1000.0, doc: "how long a frame waits for its attention map before it is skipped"}
  report_secs: {type: float, default: 10.0, doc: "seconds between rate and latency lines in the log (0 = only at the end)"}
