//! The ROS 2 messages the service reads and writes, field for field in `.msg` order (the CDR
//! layout follows it). Their definitions, for an independent encoder, are in `tests/ros2/msg/`.

pub mod builtin;
pub mod geometry;
pub mod people;
pub mod perception;
pub mod predicted;
pub mod tracked;
pub mod visualization;
