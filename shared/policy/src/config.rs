//! Which policy: encoder width, input size, embedding and head widths, the attention marks it
//! was trained with, and how its two outputs are scaled. Saved beside every checkpoint, so a
//! checkpoint always rebuilds its own network and draws its own marks.

pub use gazeflow_nn::resnet::Depth;
use serde::{Deserialize, Serialize};

/// Where the marks drawn into the input come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MarkSource {
    /// No marks: the plain frame (Agent−Att).
    None,
    /// The gaze projector's points of the frame: the recorded human attention (the paper's
    /// Agent+Att).
    Recorded,
    /// The peaks of the attention model's predicted map: what a car without a person has.
    Predicted,
}

impl MarkSource {
    /// The name used on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            MarkSource::None => "none",
            MarkSource::Recorded => "recorded",
            MarkSource::Predicted => "predicted",
        }
    }
}

impl std::str::FromStr for MarkSource {
    type Err = ConfigError;
    fn from_str(s: &str) -> Result<Self, ConfigError> {
        match s {
            "none" => Ok(MarkSource::None),
            "recorded" => Ok(MarkSource::Recorded),
            "predicted" => Ok(MarkSource::Predicted),
            other => Err(ConfigError(format!(
                "unknown marks `{other}` (none, recorded, predicted)"
            ))),
        }
    }
}

/// Why a configuration (or a setting of one) cannot be used: the reason, for the user.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct ConfigError(pub String);

/// How an attention point is drawn: an opaque filled disc of `radius` input pixels in `rgb`
/// (magenta by default: a colour the simulated and indoor scenes hardly contain, so the mark
/// cannot be mistaken for the track or an obstacle).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MarkStyle {
    /// Disc radius in pixels of the model's input.
    pub radius: f32,
    /// Colour, RGB8.
    pub rgb: [u8; 3],
}

impl Default for MarkStyle {
    fn default() -> Self {
        Self {
            radius: 3.0,
            rgb: [255, 0, 255],
        }
    }
}

/// The outputs are trained in units of about one: steering divided by `steering_scale`, speed
/// shifted by `speed_offset` and divided by `speed_scale`. The trainer sets the speed terms
/// from its training data; the network's output is turned back into radians and m/s.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OutputScale {
    /// Radians per unit of steering (the car's limit: the F1TENTH teleop's 0.46 rad).
    pub steering_scale: f32,
    /// m/s subtracted before scaling.
    pub speed_offset: f32,
    /// m/s per unit of speed.
    pub speed_scale: f32,
}

impl Default for OutputScale {
    fn default() -> Self {
        Self {
            steering_scale: 0.46,
            speed_offset: 1.5,
            speed_scale: 1.0,
        }
    }
}

impl OutputScale {
    /// (steering rad, speed m/s) in training units.
    pub fn normalise(&self, steering: f32, speed: f32) -> [f32; 2] {
        [
            steering / self.steering_scale,
            (speed - self.speed_offset) / self.speed_scale,
        ]
    }

    /// Training units back to (steering rad, speed m/s).
    pub fn denormalise(&self, out: [f32; 2]) -> (f32, f32) {
        (
            out[0] * self.steering_scale,
            out[1] * self.speed_scale + self.speed_offset,
        )
    }
}

/// The whole configuration of a policy.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PolicyConfig {
    /// Encoder depth (the paper: ResNet18).
    pub depth: Depth,
    /// Channels of the encoder's stem and first stage (torchvision: 64).
    pub width: usize,
    /// Input (width, height): the whole frame is scaled to it.
    pub input: [usize; 2],
    /// Width of the embedding after global average pooling.
    pub embedding: usize,
    /// Widths of the fully connected layers between the embedding and the two outputs.
    pub hidden: Vec<usize>,
    /// Where the marks come from (none for Agent−Att).
    pub marks: MarkSource,
    /// How a mark looks.
    pub mark_style: MarkStyle,
    /// Output scaling.
    pub output: OutputScale,
}

impl PolicyConfig {
    /// The paper's agent: ResNet18 at full width. The paper gives no input size; 320x180 keeps
    /// the camera's 16:9 and is the attention model's full-resolution input scaled by 3/8.
    pub fn paper(marks: MarkSource) -> Self {
        Self {
            depth: Depth::ResNet18,
            width: 64,
            input: [320, 180],
            embedding: 256,
            hidden: vec![128, 64],
            marks,
            mark_style: MarkStyle {
                radius: 5.0,
                ..MarkStyle::default()
            },
            output: OutputScale::default(),
        }
    }

    /// For a 2-core CPU: ResNet18 at a quarter width on a 160x90 input (a 30 FPS loop beside
    /// the simulator and the projector on one core).
    pub fn small(marks: MarkSource) -> Self {
        Self {
            width: 16,
            input: [160, 90],
            embedding: 64,
            hidden: vec![64, 32],
            mark_style: MarkStyle::default(),
            ..Self::paper(marks)
        }
    }

    /// A preset by name (`paper`, `small`).
    pub fn preset(name: &str, marks: MarkSource) -> Option<Self> {
        match name {
            "paper" => Some(Self::paper(marks)),
            "small" => Some(Self::small(marks)),
            _ => None,
        }
    }

    /// Channels of the encoder's last stage (what is pooled into the embedding).
    pub fn encoder_channels(&self) -> usize {
        8 * self.width
    }

    /// Whether the configuration can build a network.
    pub fn check(&self) -> Result<(), ConfigError> {
        self.reason().map_err(ConfigError)
    }

    fn reason(&self) -> Result<(), String> {
        let [w, h] = self.input;
        if !(32..=4096).contains(&w) || !(32..=4096).contains(&h) {
            return Err(format!("input {w}x{h} must be 32..4096 each way"));
        }
        if self.width == 0 || self.width > 512 || self.embedding == 0 {
            return Err("encoder width and embedding must be at least 1".into());
        }
        if self.hidden.contains(&0) {
            return Err("hidden layers must have at least one unit".into());
        }
        let o = self.output;
        let finite = [o.steering_scale, o.speed_offset, o.speed_scale]
            .iter()
            .all(|v| v.is_finite());
        if !finite || o.steering_scale <= 0.0 || o.speed_scale <= 0.0 {
            return Err("output scales must be finite and positive".into());
        }
        if !(self.mark_style.radius.is_finite() && self.mark_style.radius >= 0.0) {
            return Err("mark radius must be finite and not negative".into());
        }
        Ok(())
    }
}
