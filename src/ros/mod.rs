//! ROS 2 over Zenoh.

pub mod msgs;
