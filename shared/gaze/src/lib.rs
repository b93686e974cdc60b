//! Where gaze comes from before the projector maps it into the car frame: eye-tracker samples in
//! the glasses' scene-camera pixels, on the scene video's clock.
//!
//! A [`GazeSource`] is one small trait so a file replay ([`vps19::Vps19Tsv`], the paper's
//! Viewpoint VPS 19 export), the simulator's stream and a live tracker (Lab Streaming Layer,
//! Pupil Labs' network API) can all feed the same projector. Depends on nothing in the
//! workspace: the data-set importer reads the paper's recordings with it too.

pub mod run_file;
pub mod sync;
pub mod vps19;

/// One eye-tracker sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GazeSample {
    /// When it was taken, in ns on the scene video's clock (0 = the video's first frame).
    pub video_time_ns: i64,
    /// Where the wearer looked, in scene-camera pixels.
    pub scene_px: (f32, f32),
    /// The scene-video frame the tracker says it belongs to, when it says.
    pub scene_frame: Option<u64>,
}

/// Why gaze could not be read.
#[derive(Debug, thiserror::Error)]
pub enum GazeError {
    /// The file cannot be read.
    #[error("{path}: {error}")]
    Io {
        /// The file.
        path: String,
        /// The OS error.
        error: std::io::Error,
    },
    /// The file is not in the expected layout.
    #[error("{path}:{line}: {what}")]
    Format {
        /// The file.
        path: String,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        what: String,
    },
}

/// A stream of gaze samples in time order.
pub trait GazeSource {
    /// The next sample, or `None` at the end.
    fn next_sample(&mut self) -> Result<Option<GazeSample>, GazeError>;

    /// Where the samples come from, for logs.
    fn describe(&self) -> String;
}
