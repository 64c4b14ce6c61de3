//! `RosType`: a message's ROS name and RIHS01 type hash, which name its topics' keys.

/// A ROS 2 message type.
pub trait RosType {
    /// `pkg/msg/Name`.
    const NAME: &'static str;
    /// `RIHS01_<sha256 hex>` of the type description (REP 2011), as Jazzy and later put in keys.
    /// Checked against rosbags' hash of the `.msg` definitions in `tests/ros2/`.
    const HASH: &'static str;

    /// The DDS type name keys carry: `pkg::msg::dds_::Name_`.
    fn dds_name() -> String {
        dds_name(Self::NAME)
    }
}

/// `pkg/msg/Name` → `pkg::msg::dds_::Name_`.
pub fn dds_name(ros_name: &str) -> String {
    let (package, name) = ros_name
        .rsplit_once('/')
        .map_or(("", ros_name), |(p, n)| (p, n));
    format!("{}::dds_::{name}_", package.replace('/', "::"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_dds_name_of_a_message() {
        assert_eq!(
            dds_name("std_msgs/msg/String"),
            "std_msgs::msg::dds_::String_"
        );
        assert_eq!(
            dds_name("autoware_perception_msgs/msg/PredictedObjects"),
            "autoware_perception_msgs::msg::dds_::PredictedObjects_"
        );
    }
}
