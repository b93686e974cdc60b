//! From recordings to trained and evaluated models, below the commands that drive them and
//! above the model crates (`gazeflow-attention`, `gazeflow-detect`, `gazeflow-policy`) and the data set reader
//! (`gazeflow-dataset`):
//! - [`attention_maps`]: the detector's attention channel (predicted, recorded or none) and
//!   the predicted maps cached beside each recording;
//! - [`curves`]: `report.json` and `curves.png`, one way for every model;
//! - [`detection`]: labelled frames of recordings as detector samples (brightness
//!   perturbation included, as the paper's experiment needs);
//! - [`detector_report`]: a detector run's `report.json` and curves;
//! - [`detector_run`]: the detector's training epochs (augmentation, batches, the recipe's
//!   schedule) and its COCO scores on held-out samples;
//! - [`fit`]: one training loop for every model, around its [`fit::Task`];
//! - [`policy_data`]: recorded drives as the policy's examples (frame, attention points, the
//!   expert's command);
//! - [`policy_report`]: a policy run's `report.json`, curves and the paper's measure;
//! - [`policy_drive`]: a policy driving the simulated car in closed loop, in lockstep, and
//!   the expert's drive as the reference;
//! - [`run`]: the run folder every trainer writes and resumes from;
//! - [`tasks`]: the three models' trainers as tasks of the one loop;
//! - [`report`]: the epochs, best epoch and time every run's report shares.

pub mod attention_maps;
pub mod curves;
pub mod detection;
pub mod detector_report;
pub mod detector_run;
pub mod fit;
pub mod policy_data;
pub mod policy_drive;
pub mod policy_report;
pub mod report;
pub mod run;
pub mod tasks;

/// Why data could not be read or a model not be run.
#[derive(Debug, thiserror::Error)]
pub enum LearnError {
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// What the system said.
        #[source]
        source: std::io::Error,
    },
    /// A recording could not be read as training data.
    #[error(transparent)]
    Dataset(#[from] gazeflow_dataset::DatasetError),
    /// A recording could not be read.
    #[error(transparent)]
    Read(#[from] gazeflow_record::ReadError),
    /// A cache file could not be written.
    #[error(transparent)]
    Record(#[from] gazeflow_record::RecordError),
    /// The attention model could not be loaded.
    #[error(transparent)]
    AttentionModel(#[from] gazeflow_attention::checkpoint::CheckpointError),
    /// The attention model could not run on a frame.
    #[error(transparent)]
    Predict(#[from] gazeflow_attention::predict::PredictError),
    /// The detector could not run on a frame.
    #[error(transparent)]
    Infer(#[from] gazeflow_detect::infer::InferError),
    /// A frame's pixels do not fit its size.
    #[error(transparent)]
    Frame(#[from] gazeflow_msg::ViewError),
    /// A run's file is not the JSON it should be.
    #[error("{path}: {source}")]
    Json {
        /// The file.
        path: String,
        /// What the parser said.
        #[source]
        source: serde_json::Error,
    },
    /// A checkpoint could not be written.
    #[error(transparent)]
    Checkpoint(#[from] gazeflow_nn::checkpoint::CheckpointError),
    /// An optimiser's state could not be written or read.
    #[error(transparent)]
    Optimizer(#[from] gazeflow_nn::checkpoint::OptimizerFileError),
    /// A report's curves could not be drawn.
    #[error(transparent)]
    Plot(#[from] gazeflow_plot::PlotError),
    /// A recording lacks what detection needs.
    #[error("{path}: {what}")]
    Unusable {
        /// The recording.
        path: String,
        /// What is missing.
        what: String,
    },
}
