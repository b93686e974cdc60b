//! From the eye tracker's view to the car camera's pixels.
//!
//! The driver watches the car camera's stream on a monitor while wearing eye-tracking glasses;
//! the glasses report gaze in their own scene camera's pixels. Because the monitor is flat, the
//! car frame appears in the scene view under a homography. [`register`] finds it per scene
//! frame (FAST corners and BRIEF descriptors from `imageproc`, ratio-tested matches, RANSAC and
//! a normalised DLT on `nalgebra`), [`track`] smooths it over time and interpolates it to each
//! gaze sample's instant, and [`project`] groups the mapped gaze per car frame, dropping (and
//! counting) what falls outside. The gaze-projector node and `gazeflow bench projector` are thin
//! shells around [`project::Projector`].

pub mod calibration;
pub mod features;
pub mod homography;
pub mod matching;
pub mod project;
pub mod register;
pub mod track;

pub use homography::Homography;
pub use register::{RegisterError, RegisterParams, Registrar, Registration};
