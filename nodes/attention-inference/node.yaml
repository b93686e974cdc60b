description: >-
  Attention inference. Predicts the driver's attention map from each camera frame with the
  paper's U-Net++ (scSE) model, publishing a mono8 map at camera resolution with the frame's
  lineage; when slower than the camera it skips to the newest frame instead of queueing latency.
inputs:
  frame: {type: frame, doc: "camera frames, rgb8"}
outputs:
  attention: {type: attention_map, doc: "predicted attention map, mono8 at the frame's size; one per processed frame, with its lineage"}
params:
  model: {type: string, doc: "checkpoint: NAME.bpk (with NAME.json beside it, as training writes) or an smp state_dict as .safetensors (then set preset)"}
  preset: {type: string, values: ["", resnet34, resnet18, small], default: "", doc: "configuration of a .safetensors checkpoint: resnet34, resnet18 or small"}
  backend: {type: string, values: [flex, wgpu], default: flex, doc: "flex (CPU) or wgpu (GPU; built with GAZEFLOW_FEATURES=gazeflow-attention/wgpu, see the README)"}
  report_secs: {type: float, default: 10.0, doc: "seconds between rate and latency lines in the log (0 = only at the end)"}
