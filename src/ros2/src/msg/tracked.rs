//! `autoware_perception_msgs/msg/TrackedObjects`: what Autoware's tracker publishes.

use serde::{Deserialize, Serialize};

use crate::msg::builtin::Header;
use crate::msg::geometry::{AccelWithCovariance, PoseWithCovariance, TwistWithCovariance};
use crate::msg::perception::{ObjectClassification, Shape, Uuid};
use crate::ros_type::RosType;

/// `autoware_perception_msgs/msg/TrackedObjectKinematics`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TrackedObjectKinematics {
    /// Pose in the header's frame.
    pub pose_with_covariance: PoseWithCovariance,
    /// Velocity.
    pub twist_with_covariance: TwistWithCovariance,
    /// Acceleration.
    pub acceleration_with_covariance: AccelWithCovariance,
    /// 0 unavailable, 1 sign unknown, 2 available.
    pub orientation_availability: u8,
    /// Whether the tracker thinks the object stands still.
    pub is_stationary: bool,
}

/// `autoware_perception_msgs/msg/TrackedObject`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TrackedObject {
    /// The track's id.
    pub object_id: Uuid,
    /// How likely the object exists, 0..1.
    pub existence_probability: f32,
    /// What it may be, with probabilities.
    pub classification: Vec<ObjectClassification>,
    /// Where it is and how it moves.
    pub kinematics: TrackedObjectKinematics,
    /// Its shape.
    pub shape: Shape,
}

/// `autoware_perception_msgs/msg/TrackedObjects`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TrackedObjects {
    /// Stamp and frame of every pose.
    pub header: Header,
    /// The tracked objects.
    pub objects: Vec<TrackedObject>,
}

impl RosType for TrackedObjects {
    const NAME: &'static str = "autoware_perception_msgs/msg/TrackedObjects";
    const HASH: &'static str =
        "RIHS01_3559bd4e62ce8a4d96e32720c02bbe656cc090bb2b3f3f91f52a7c3ab095417a";
}
