//! Perception: from a camera frame to the body-frame error to the floating target (paper
//! section "Visual Feedback").
//!
//! [`apriltag`] detects the tags (the crate's only FFI and only `unsafe`); [`camera`] models
//! the lens; [`pose`] turns a detection into the tag pose in the camera frame and [`error`]
//! that pose into the body-frame tracking error, which [`estimator`] filters into errors and
//! rates; [`pipeline`] chains them for the closed loop and for replay; [`render`] is the
//! synthetic camera that tests and simulates all of them.
pub mod apriltag;
pub mod camera;
pub mod error;
pub mod estimator;
pub mod pipeline;
pub mod pose;
pub mod render;
