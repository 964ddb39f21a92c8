//! Integration tests of the kinematics module.
