//! ROS 2 over Zenoh: the engine on a ROS 2 system that runs the Zenoh middleware
//! (rmw_zenoh), without a ROS installation on this side.
//!
//! - [`msgs`]: the message types exchanged and their CDR codecs;
//! - [`wire`]: rmw_zenoh's keys, liveliness tokens, attachments and GIDs;
//! - [`spec`]: the mission's `plant.ros2` section (names, types, frames, clock, Zenoh);
//! - [`node`]: a ROS node on a Zenoh session (TCP only, endpoints pinned);
//! - [`plant`]: [`plant::RosPlant`], the [`crate::plant::Plant`] a real boat, a ROS simulator
//!   or `quadboat sim serve` is reached through;
//! - [`serve`]: `quadboat sim serve`, the built-in simulator behind the same topics.

pub mod msgs;
pub mod node;
pub mod plant;
pub mod serve;
pub mod spec;
pub mod wire;
