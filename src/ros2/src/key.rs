//! A topic's key expression: `<domain>/<topic without its leading '/'>/<dds type>/<type hash>`,
//! the exact key a ROS subscriber declares (any difference is silence).

use crate::distro::Distro;
use crate::ros_type::RosType;

/// The key of topic `fqn` (a resolved name) carrying `T` in `domain`.
pub fn topic_key<T: RosType>(domain: u32, fqn: &str, distro: Distro) -> String {
    format!(
        "{domain}/{}/{}/{}",
        fqn.trim_start_matches('/'),
        T::dds_name(),
        distro.type_hash::<T>()
    )
}

/// Every type on topic `fqn`: what a subscriber declares to see wrong types too.
pub fn topic_any_type(domain: u32, fqn: &str) -> String {
    format!("{domain}/{}/*/*", fqn.trim_start_matches('/'))
}

/// The type and hash chunks of a key under `topic_any_type(domain, fqn)`.
pub fn type_of<'k>(key: &'k str, domain: u32, fqn: &str) -> Option<(&'k str, &'k str)> {
    let prefix = format!("{domain}/{}/", fqn.trim_start_matches('/'));
    let rest = key.strip_prefix(&prefix)?;
    rest.split_once('/').filter(|(_, h)| !h.contains('/'))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // tests may unwrap
mod tests {
    use super::*;
    use crate::msg::people::People;

    #[test]
    fn keys_per_distro() {
        assert_eq!(
            topic_key::<People>(0, "/people", Distro::Jazzy),
            "0/people/people_msgs::msg::dds_::People_/\
             RIHS01_9ea98a5e58f833a9532957bca23a6b8006a12885d5a16c8ca41dd901d10c33b6"
        );
        assert_eq!(
            topic_key::<People>(3, "/robot1/people", Distro::Humble),
            "3/robot1/people/people_msgs::msg::dds_::People_/TypeHashNotSupported"
        );
    }

    #[test]
    fn the_type_of_a_received_key() {
        let key = topic_key::<People>(0, "/robot1/people", Distro::Jazzy);
        let (dds, hash) = type_of(&key, 0, "/robot1/people").unwrap();
        assert_eq!(dds, "people_msgs::msg::dds_::People_");
        assert_eq!(hash, People::HASH);
        assert_eq!(type_of("0/robot1/people/x", 0, "/robot1/people"), None);
    }
}
