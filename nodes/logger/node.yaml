description: >-
  Logger. Records graph outputs to MCAP files that Foxglove opens without plugins (frames and
  maps as foxglove.RawImage, gaze and detections as foxglove.ImageAnnotations, the rest as JSON),
  each message with its gazeflow header. With no inputs listed it records every output of every
  other node. Never slows a producer: a bounded queue drops and counts, and the counts go into
  the file.
recorder: true
inputs: {}
outputs: {}
params:
  path: {type: string, default: "recordings/{time}.mcap", doc: "file to write; {time} becomes the UTC start time (2026-12-13T09-30-00Z); relative to the launcher's working directory; parent directories are created"}
  compression: {type: string, values: [zstd, lz4, none], default: zstd, doc: "chunk compression: zstd, lz4 or none"}
  level: {type: int, default: 1, doc: "compression level (zstd 1 keeps up with 300 MB/s on 2 cores)"}
  chunk_mb: {type: float, default: 8, doc: "target chunk size (uncompressed); a kill -9 loses at most the chunk being written"}
  flush_secs: {type: float, default: 1.0, doc: "finish the current chunk at least this often, so a crash loses at most this much; 0 = only by size"}
  queue_mb: {type: float, default: 512, doc: "most bytes waiting for the disk; beyond it new messages are dropped and counted"}
  split_mb: {type: float, default: 0, doc: "start a new file (PATH_001.mcap, ...) after this many MB of messages; 0 = never"}
  split_secs: {type: float, default: 0, doc: "start a new file after this many seconds; 0 = never"}
  image_codec: {type: string, values: [raw, png, jpeg], default: raw, doc: "frames and maps: raw (foxglove.RawImage, byte-exact), png (foxglove.CompressedImage, lossless) or jpeg (CompressedImage, lossy, about 10x smaller); 16-bit and float images stay raw"}
  jpeg_quality: {type: int, default: 90, doc: "JPEG quality 1-100 when image_codec is jpeg"}
  threads: {type: int, default: 0, doc: "zstd worker threads beside the writer thread (0 = none); more sustain higher rates on a free core"}
