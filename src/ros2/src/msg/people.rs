//! `people_msgs` (wg-perception/people, ROS 2 branch): the people a tracker sees, as Nav2's social
//! layers read them.

use serde::{Deserialize, Serialize};

use crate::msg::builtin::Header;
use crate::msg::geometry::Point;
use crate::ros_type::RosType;

/// `people_msgs/msg/Person`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Person {
    /// The track's name: its id.
    pub name: String,
    /// Position in the header's frame, metres.
    pub position: Point,
    /// Velocity, m/s.
    pub velocity: Point,
    /// How sure the tracker is, 0..1.
    pub reliability: f64,
    /// Names of the tags.
    pub tagnames: Vec<String>,
    /// The tags' values.
    pub tags: Vec<String>,
}

/// `people_msgs/msg/People`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct People {
    /// Stamp and frame of every position.
    pub header: Header,
    /// The people.
    pub people: Vec<Person>,
}

impl RosType for People {
    const NAME: &'static str = "people_msgs/msg/People";
    const HASH: &'static str =
        "RIHS01_9ea98a5e58f833a9532957bca23a6b8006a12885d5a16c8ca41dd901d10c33b6";
}
