//! ROS 2 over Zenoh without ROS: what a program needs to be a node that ROS 2 robots using
//! `rmw_zenoh_cpp` talk to (`../shared/spec/ros2_zenoh.md` has the conventions and where they
//! were read): topic keys per distro ([`key`]), CDR payloads ([`cdr`]), the attachment of every
//! publication ([`attachment`]), graph tokens and GIDs ([`graph`], [`qos`]), names ([`name`]),
//! and the messages of the NeuroSyM service ([`msg`]). No zenoh here: the server brings its
//! session.

pub mod attachment;
pub mod cdr;
pub mod distro;
pub mod graph;
pub mod key;
pub mod msg;
pub mod name;
pub mod qos;
pub mod ros_type;

pub use distro::Distro;
pub use ros_type::RosType;
