//! The paper's obstacle detector: YOLOv7-tiny (Wang et al. 2022, the reference's
//! `yolov7-tiny.yaml`) over a 3-channel frame (YOLOv7) or a frame with the predicted human
//! attention map as a 4th channel (Att-YOLOv7, the paper's model; only the first convolution
//! differs). One crate for training, evaluation and the detector node, so all three build the
//! same network from the same [`DetectorConfig`].
//!
//! - [`config`]: presets (`tiny`, the paper-scale model; `small`, for a 2-core CPU) and the
//!   letterbox geometry.
//! - [`blocks`] and [`yolo`]: the network (ELAN-T blocks, SPP-CSP, PAN neck, IDetect heads).
//! - [`boxes`]: boxes, IoU and CIoU; [`decode`]: head outputs → scored boxes → class-wise NMS
//!   → frame pixels; [`map`]: COCO-style mAP@.5 and mAP@.5:.95; [`infer`]: frames (and
//!   their attention maps) to detections in frame pixels, for validation, evaluation and the
//!   node; [`import`]: weights in the reference implementation's names (safetensors).
//! - [`augment`]: Mosaic, affine, flip and HSV, every channel moved together.
//! - [`assign`], [`loss`] and [`train`]: the reference's simple target assignment, CIoU +
//!   BCE loss, and one SGD step of the paper's recipe with an EMA of the weights.

pub mod assign;
pub mod augment;
pub mod blocks;
pub mod boxes;
pub mod checkpoint;
pub mod config;
pub mod decode;
pub mod import;
pub mod infer;
pub mod loss;
pub mod map;
pub mod train;
pub mod yolo;

pub use burn::tensor::Device;
pub use config::DetectorConfig;
pub use yolo::Detector;
