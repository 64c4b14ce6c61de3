//! `autoware_perception_msgs/msg/PredictedObjects`: predicted paths with confidences, as
//! Autoware's planners read them.

use serde::{Deserialize, Serialize};

use crate::msg::builtin::{Duration, Header};
use crate::msg::geometry::{AccelWithCovariance, Pose, PoseWithCovariance, TwistWithCovariance};
use crate::msg::perception::{ObjectClassification, Shape, Uuid};
use crate::ros_type::RosType;

/// `autoware_perception_msgs/msg/PredictedPath`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PredictedPath {
    /// Poses `time_step` apart, the first at the header's stamp.
    pub path: Vec<Pose>,
    /// Time between two poses.
    pub time_step: Duration,
    /// How likely this path is among the object's paths, 0..1.
    pub confidence: f32,
}

/// `autoware_perception_msgs/msg/PredictedObjectKinematics`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PredictedObjectKinematics {
    /// The pose now.
    pub initial_pose_with_covariance: PoseWithCovariance,
    /// The velocity now.
    pub initial_twist_with_covariance: TwistWithCovariance,
    /// The acceleration now.
    pub initial_acceleration_with_covariance: AccelWithCovariance,
    /// The predicted paths.
    pub predicted_paths: Vec<PredictedPath>,
}

/// `autoware_perception_msgs/msg/PredictedObject`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PredictedObject {
    /// The track's id.
    pub object_id: Uuid,
    /// How likely the object exists, 0..1.
    pub existence_probability: f32,
    /// What it may be, with probabilities.
    pub classification: Vec<ObjectClassification>,
    /// Where it is and where it may go.
    pub kinematics: PredictedObjectKinematics,
    /// Its shape.
    pub shape: Shape,
}

/// `autoware_perception_msgs/msg/PredictedObjects`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PredictedObjects {
    /// Stamp and frame of the input the prediction is for.
    pub header: Header,
    /// The objects.
    pub objects: Vec<PredictedObject>,
}

impl RosType for PredictedObjects {
    const NAME: &'static str = "autoware_perception_msgs/msg/PredictedObjects";
    const HASH: &'static str =
        "RIHS01_b63151309c3323bb6e3f09c54b3358aa53a8e66937a1cde15c5d5ede1ef80a08";
}
