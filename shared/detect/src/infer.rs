//! Frames to detections, the path training's validation, `gazeflow eval detector` and the
//! detector node share: a camera frame (and, for a 4-channel model, its attention map) packed
//! into a [`Sample`], letterboxed to the network input, run, decoded and mapped back to frame
//! pixels. One implementation, so a model scores the same in its report as on the car.

use crate::augment::{warp, Sample};
use crate::config::Letterbox;
use crate::decode::{decode, to_frame, DecodeOptions, Detection, LevelData};
use crate::{Detector, DetectorConfig};
use burn::tensor::{Device, Tensor, TensorData};
use gazeflow_msg::{ImageView, ViewError};

/// Why a frame gave no detections.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum InferError {
    /// The frame's pixels do not fit its geometry.
    #[error(transparent)]
    BadFrame(#[from] ViewError),
    /// The frame has another pixel size than RGB8's 3 bytes.
    #[error("frame of {0} bytes a pixel, not RGB8's 3")]
    NotRgb8(usize),
    /// The attention map is missing for a 4-channel model or has another size than the frame.
    #[error("the model takes {channels} channels; attention map of {got} bytes for a {width}x{height} frame")]
    BadAttention {
        /// The model's input channels.
        channels: usize,
        /// Bytes of map given (0: none).
        got: usize,
        /// Frame width.
        width: usize,
        /// Frame height.
        height: usize,
    },
}

/// A packed sample of an RGB8 frame and, when given, its mono8 attention map (`width *
/// height` bytes) as the 4th channel; no objects.
pub fn frame_sample(frame: ImageView<'_>, attention: Option<&[u8]>) -> Result<Sample, InferError> {
    if frame.bytes_per_pixel() != 3 {
        return Err(InferError::NotRgb8(frame.bytes_per_pixel()));
    }
    let (width, height) = frame.size();
    if let Some(map) = attention {
        if map.len() != width * height {
            return Err(InferError::BadAttention {
                channels: 4,
                got: map.len(),
                width,
                height,
            });
        }
    }
    let channels = if attention.is_some() { 4 } else { 3 };
    let mut pixels = Vec::with_capacity(width * height * channels);
    for (y, line) in frame.rows().enumerate() {
        match attention {
            None => pixels.extend_from_slice(line),
            Some(map) => {
                for (x, px) in line.chunks_exact(3).enumerate() {
                    pixels.extend_from_slice(px);
                    pixels.push(map[y * width + x]);
                }
            }
        }
    }
    Ok(Sample {
        width,
        height,
        channels,
        pixels,
        objects: Vec::new(),
    })
}

/// `frame` scaled to fit `input` (`[width, height]`) without the padding: what training keeps
/// of a frame (Mosaic and the letterbox pad it later), objects scaled with it.
pub fn fit(frame: &Sample, input: [usize; 2]) -> Sample {
    let lb = Letterbox::fit([frame.width, frame.height], input);
    warp(frame, lb.size[0], lb.size[1], lb.scale, (0.0, 0.0))
}

/// Samples of one size as a `[n, channels, height, width]` batch in 0..1.
///
/// # Panics
/// If the samples differ in size or channels (a caller's bug: they come from one letterbox).
pub fn batch(samples: &[&Sample], device: &Device) -> Tensor<4> {
    let Some(first) = samples.first() else {
        return Tensor::zeros([0, 3, 1, 1], device);
    };
    let (w, h, c) = (first.width, first.height, first.channels);
    let plane = w * h;
    let mut data = vec![0.0f32; samples.len() * c * plane];
    for (i, s) in samples.iter().enumerate() {
        assert!(
            (s.width, s.height, s.channels) == (w, h, c),
            "one batch, one size"
        );
        let dst = &mut data[i * c * plane..(i + 1) * c * plane];
        for (p, px) in s.pixels.chunks_exact(c).enumerate() {
            for (ch, &v) in px.iter().enumerate() {
                dst[ch * plane + p] = v as f32 / 255.0;
            }
        }
    }
    Tensor::from_data(TensorData::new(data, [samples.len(), c, h, w]), device)
}

/// `s` padded right and bottom to `input` (the letterbox's padding: grey, no attention).
pub fn pad_to(s: &Sample, input: [usize; 2]) -> Sample {
    if [s.width, s.height] == input {
        return s.clone();
    }
    warp(s, input[0], input[1], 1.0, (0.0, 0.0))
}

/// A loaded detector ready to run on frames.
pub struct FrameDetector {
    model: Detector,
    cfg: DetectorConfig,
    device: Device,
    opts: DecodeOptions,
}

impl FrameDetector {
    /// Wraps `model` in its inference form (evaluation mode, batch norms folded) with the
    /// decode thresholds `opts`.
    pub fn new(model: Detector, cfg: DetectorConfig, device: Device, opts: DecodeOptions) -> Self {
        Self {
            model: burn::module::Module::valid(&model).fold(),
            cfg,
            device,
            opts,
        }
    }

    /// The network's configuration.
    pub fn config(&self) -> &DetectorConfig {
        &self.cfg
    }

    /// Detections in frame pixels for each packed frame sample (3 or 4 channels as the model
    /// takes; frames of any size, each letterboxed on its own).
    pub fn detect(&self, frames: &[&Sample]) -> Result<Vec<Vec<Detection>>, InferError> {
        let input = self.cfg.input;
        let mut boxed = Vec::with_capacity(frames.len());
        for f in frames {
            if f.channels != self.cfg.in_channels {
                return Err(InferError::BadAttention {
                    channels: self.cfg.in_channels,
                    got: if f.channels == 4 {
                        f.width * f.height
                    } else {
                        0
                    },
                    width: f.width,
                    height: f.height,
                });
            }
            boxed.push(pad_to(&fit(f, input), input));
        }
        let refs: Vec<&Sample> = boxed.iter().collect();
        let out = self.model.forward(batch(&refs, &self.device));
        let levels: Vec<LevelData> = out.into_iter().map(LevelData::from_tensor).collect();
        let dets = decode(&levels, &self.cfg, self.opts);
        Ok(dets
            .into_iter()
            .zip(frames)
            .map(|(d, f)| {
                let lb = Letterbox::fit([f.width, f.height], input);
                to_frame(d, lb, [f.width, f.height])
            })
            .collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_pack_with_their_map_and_a_bad_map_or_encoding_is_refused() {
        let rgb: Vec<u8> = (0..2 * 8).map(|i| i as u8).collect(); // 2x2, stride 8
        let map = [200u8, 201, 202, 203];
        let view = ImageView::rgb8(&rgb, (2, 2), 8).expect("fits");
        let s = frame_sample(view, Some(&map)).expect("fits");
        assert_eq!(s.channels, 4);
        assert_eq!(&s.pixels[..8], &[0, 1, 2, 200, 3, 4, 5, 201]);
        assert_eq!(&s.pixels[8..], &[8, 9, 10, 202, 11, 12, 13, 203]);
        assert!(frame_sample(view, Some(&map[..3])).is_err(), "short map");
        let mono = ImageView::new(&rgb, (2, 2), 8, 1).expect("fits");
        assert_eq!(frame_sample(mono, None).err(), Some(InferError::NotRgb8(1)));
    }

    #[test]
    fn a_batch_is_channel_first_in_0_to_1() {
        let s = Sample {
            width: 2,
            height: 1,
            channels: 4,
            pixels: vec![255, 0, 0, 51, 0, 255, 0, 102],
            objects: Vec::new(),
        };
        let d = Device::flex();
        let t: Vec<f32> = batch(&[&s], &d).into_data().try_to_vec().expect("f32");
        let want = [1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.2, 0.4];
        assert!(
            t.iter().zip(want).all(|(a, b)| (a - b).abs() < 1e-6),
            "{t:?}"
        );
    }
}
