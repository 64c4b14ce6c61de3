//! `InputTopic`: an input topic of the ROS 2 interface: its type, its key, and the check that a
//! received key carries that type (any other type or hash on the topic is a wrong type).

use neurosym_ros2::msg::people::People;
use neurosym_ros2::msg::tracked::TrackedObjects;
use neurosym_ros2::{Distro, RosType, key};

use crate::ros2::input::InputKind;

/// One input topic.
#[derive(Debug, Clone)]
pub struct InputTopic {
    /// What it carries.
    pub kind: InputKind,
    /// Its fully qualified name.
    pub fqn: String,
    /// The robot it belongs to (an index into the node's outputs).
    pub robot: usize,
    /// Its history's name in the table, and its key for "latest per key" in the predict queue
    /// (`ros2/<fqn>`, never a stream's name: those are one key chunk).
    pub history: String,
    /// `ROS_DOMAIN_ID`.
    pub domain: u32,
    /// The DDS type name keys must carry.
    pub dds: String,
    /// The type-hash chunk keys must carry.
    pub hash: &'static str,
}

impl InputTopic {
    /// The topic `fqn` of `kind`, of robot `robot`, for `distro` in `domain`.
    pub fn new(kind: InputKind, fqn: String, robot: usize, domain: u32, distro: Distro) -> Self {
        let (dds, hash) = match kind {
            InputKind::TrackedObjects => (
                TrackedObjects::dds_name(),
                distro.type_hash::<TrackedObjects>(),
            ),
            InputKind::People => (People::dds_name(), distro.type_hash::<People>()),
        };
        Self {
            kind,
            history: format!("ros2{fqn}"),
            fqn,
            robot,
            domain,
            dds,
            hash,
        }
    }

    /// The key the subscriber declares: every type on the topic, so wrong ones are counted.
    pub fn subscription_key(&self) -> String {
        key::topic_any_type(self.domain, &self.fqn)
    }

    /// Checks that a received key carries the topic's type and hash.
    pub fn check_key(&self, received: &str) -> Result<(), String> {
        match key::type_of(received, self.domain, &self.fqn) {
            Some((dds, hash)) if dds == self.dds && hash == self.hash => Ok(()),
            Some((dds, hash)) => Err(format!(
                "a {dds} ({hash}) on {}, which carries {} ({})",
                self.fqn, self.dds, self.hash
            )),
            None => Err(format!("the key {received} is not of topic {}", self.fqn)),
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // tests may unwrap
mod tests {
    use super::*;

    #[test]
    fn only_the_topics_type_and_hash_pass() {
        let t = InputTopic::new(InputKind::People, "/people".into(), 0, 0, Distro::Jazzy);
        assert_eq!(t.subscription_key(), "0/people/*/*");
        assert_eq!(t.history, "ros2/people");
        let good = key::topic_key::<People>(0, "/people", Distro::Jazzy);
        assert!(t.check_key(&good).is_ok());
        let humble = key::topic_key::<People>(0, "/people", Distro::Humble);
        assert!(t.check_key(&humble).is_err());
        let wrong = "0/people/std_msgs::msg::dds_::String_/RIHS01_df66";
        assert!(t.check_key(wrong).unwrap_err().contains("std_msgs"));
    }
}
