//! What `autoware_perception_msgs` shares between tracked and predicted objects: the object id,
//! its classification and its shape.

use serde::{Deserialize, Serialize};

use crate::msg::geometry::{Polygon, Vector3};

/// `unique_identifier_msgs/msg/UUID`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Uuid {
    /// The 16 bytes.
    pub uuid: [u8; 16],
}

impl Uuid {
    /// A stable id for a track known by name only (a `people_msgs/Person`): XXH3-128 of the
    /// name.
    pub fn from_name(name: &str) -> Self {
        Self {
            uuid: xxhash_rust::xxh3::xxh3_128(name.as_bytes()).to_le_bytes(),
        }
    }

    /// The bytes as 32 lowercase hex digits.
    pub fn hex(&self) -> String {
        self.uuid.iter().map(|b| format!("{b:02x}")).collect()
    }
}

/// `autoware_perception_msgs/msg/ObjectClassification`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct ObjectClassification {
    /// One of the `ObjectClassification::*` labels.
    pub label: u8,
    /// How likely the label is, 0..1.
    pub probability: f32,
}

impl ObjectClassification {
    /// `UNKNOWN`.
    pub const UNKNOWN: u8 = 0;
    /// `PEDESTRIAN`.
    pub const PEDESTRIAN: u8 = 7;
    /// The largest label the message defines (`UNDER_DRIVABLE`).
    pub const MAX_LABEL: u8 = 11;
}

/// `autoware_perception_msgs/msg/Shape`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Shape {
    /// `BOUNDING_BOX` (0), `CYLINDER` (1) or `POLYGON` (2).
    #[serde(rename = "type")]
    pub kind: u8,
    /// The footprint, for `POLYGON`.
    pub footprint: Polygon,
    /// Size, metres (a cylinder's diameter in x, its height in z).
    pub dimensions: Vector3,
}

impl Shape {
    /// `CYLINDER`.
    pub const CYLINDER: u8 = 1;
}
