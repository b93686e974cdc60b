description: >-
  Foxglove live view. Serves the running graph over the Foxglove WebSocket protocol (the
  foxglove SDK's server), so Foxglove shows it live: Open connection, Foxglove WebSocket,
  ws://127.0.0.1:8765. Every stream has the logger's topic name and schema (frames and maps as
  foxglove.RawImage or CompressedImage, gaze and detections as foxglove.ImageAnnotations, the rest
  JSON), so a layout made on a recording works live; /gazeflow/health carries what `gazeflow
  list` shows, once a second, for plot panels. With no inputs listed it serves every output of
  every other node. Never slows a producer: a message is copied only while a client subscribes
  to its channel, the newest one wins while the encoder is busy, and a client that reads slowly
  loses its oldest queued messages, never the graph's.
recorder: true
recorder_queue: 2       # newest wins: a live view never needs an old frame
inputs: {}
outputs: {}
params:
  address: {type: string, default: "127.0.0.1:8765", doc: "host:port to listen on; loopback by default (use 0.0.0.0:8765 to let other machines connect); port 0 picks a free one (printed)"}
  image_codec: {type: string, values: [raw, jpeg, png], default: raw, doc: "frames and maps: raw (foxglove.RawImage, as sent), jpeg (CompressedImage, about 10x fewer bytes for Wi-Fi) or png (CompressedImage, lossless); 16-bit and float images stay raw"}
  jpeg_quality: {type: int, default: 80, doc: "JPEG quality 1-100 when image_codec is jpeg"}
  downscale: {type: int, default: 1, doc: "divide the width and height of every frame by this (1-16, area average), and every gaze point and detection with them so overlays still fit; attention maps keep their size"}
  health_hz: {type: float, default: 1.0, doc: "how often /gazeflow/health is published; 0 = never"}
  backlog: {type: int, default: 32, doc: "messages queued per client before its oldest are dropped (the SDK's per-client queue): bounds each client's memory"}
