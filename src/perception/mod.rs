//! Perception: from a camera frame to the body-frame error to the floating target (paper
//! section "Visual Feedback").
//!
//! [`apriltag`] detects the tags (the crate's only FFI and only `unsafe`); [`camera`] models
//! the lens; [`pose`] turns a detection into the tag pose in the camera frame.
pub mod apriltag;
pub mod camera;
pub mod pose;
