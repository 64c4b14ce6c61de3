//! `Ros2Config`: the `[ros2]` table of the service configuration (the ROS 2 interface over
//! rmw_zenoh's wire format; docs/ros2.md).

use neurosym_ros2::qos::Qos;
use neurosym_ros2::{Distro, name};
use serde::{Deserialize, Serialize};

use crate::config_error::ConfigError;

/// Most paths per person a `PredictedObject` carries here (Autoware's PredictedPath list).
pub const MAX_PATHS: u32 = 10;

/// Settings of the ROS 2 interface. Off by default; every field has a default. Histories,
/// their limits and expiry are the streaming mode's (`[stream]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Ros2Config {
    /// Be a ROS 2 node at all.
    pub enabled: bool,
    /// The robot's distro: `humble` (no type hashes in keys), `jazzy` or `kilted`.
    pub distro: Distro,
    /// `ROS_DOMAIN_ID`.
    pub domain_id: u32,
    /// The node's namespace; relative topic names resolve in it.
    pub namespace: String,
    /// The node's name (`ros2 node list`).
    pub node_name: String,
    /// Robots served by this node, by namespace (e.g. `["/robot1", "/robot2"]`): relative topic
    /// names resolve in each (one history per robot and input topic, its outputs in its
    /// namespace). Empty: relative names resolve in `namespace`, for one robot.
    pub robot_namespaces: Vec<String>,
    /// Autoware `TrackedObjects` in; `""` subscribes to none.
    pub tracked_objects_topic: String,
    /// `people_msgs/People` in; `""` subscribes to none.
    pub people_topic: String,
    /// Autoware `PredictedObjects` out, one message per forecast.
    pub predicted_objects_topic: String,
    /// `visualization_msgs/MarkerArray` out (a line strip per path, for RViz); `""` publishes
    /// none.
    pub markers_topic: String,
    /// Classification labels taken as people from `TrackedObjects` (7 is `PEDESTRIAN`); an
    /// object is taken when its most probable label is one of them.
    pub labels: Vec<u8>,
    /// The model to forecast with (a name or `default`).
    pub model: String,
    /// Paths per person, each with its confidence (1..=10).
    pub paths: u32,
    /// The seed of every forecast's draws; unset, each forecast draws a fresh one (as a
    /// predict query without `seed` does). Set it to make replays reproducible.
    pub seed: Option<u64>,
    /// A track whose position moved further than this between two messages starts a new
    /// history (a reused id, a tracker's swap), metres.
    pub jump_distance_m: f64,
    /// Least time between two forecasts of a topic (message stamps), seconds; 0 forecasts
    /// every message.
    pub forecast_interval_s: f64,
    /// How long RViz shows a marker, seconds, so stale paths vanish.
    pub marker_lifetime_s: f64,
    /// The QoS of every publisher and subscription (reliable, keep-last 10 by default;
    /// durability is volatile).
    pub qos: Qos,
    /// Least seconds between two log lines of one cause of bad input.
    pub log_interval_s: f64,
}

impl Default for Ros2Config {
    fn default() -> Self {
        Self {
            enabled: false,
            distro: Distro::Jazzy,
            domain_id: 0,
            namespace: "/".into(),
            node_name: "neurosym".into(),
            robot_namespaces: Vec::new(),
            tracked_objects_topic: "/perception/object_recognition/tracking/objects".into(),
            people_topic: "/people".into(),
            predicted_objects_topic: "/neurosym/predicted_objects".into(),
            markers_topic: "/neurosym/markers".into(),
            labels: vec![7],
            model: "default".into(),
            paths: 6,
            seed: None,
            jump_distance_m: 2.0,
            forecast_interval_s: 0.0,
            marker_lifetime_s: 0.5,
            qos: Qos::default(),
            log_interval_s: 10.0,
        }
    }
}

/// The resolved names of one robot's topics (`None`: not used).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Topics {
    /// `TrackedObjects` in.
    pub tracked: Option<String>,
    /// `People` in.
    pub people: Option<String>,
    /// `PredictedObjects` out.
    pub predicted: String,
    /// `MarkerArray` out.
    pub markers: Option<String>,
}

impl Ros2Config {
    /// Every robot's topics, resolved in its namespace, or the setting that names no valid
    /// topic.
    pub fn robots(&self) -> Result<Vec<Topics>, ConfigError> {
        if self.robot_namespaces.is_empty() {
            return Ok(vec![self.topics_in(&self.namespace, "ros2.namespace")?]);
        }
        let robots: Vec<Topics> = self
            .robot_namespaces
            .iter()
            .map(|ns| self.topics_in(ns, "ros2.robot_namespaces"))
            .collect::<Result<_, _>>()?;
        let shared = |key: &'static str, value: &str, name: fn(&Topics) -> Option<&str>| {
            let mut names: Vec<&str> = robots.iter().filter_map(name).collect();
            names.sort_unstable();
            if names.windows(2).any(|w| w[0] == w[1]) {
                return Err(ConfigError::invalid(
                    key,
                    value,
                    "is absolute, so every robot of ros2.robot_namespaces would share it; make it relative",
                ));
            }
            Ok(())
        };
        shared(
            "ros2.tracked_objects_topic",
            &self.tracked_objects_topic,
            |t| t.tracked.as_deref(),
        )?;
        shared("ros2.people_topic", &self.people_topic, |t| {
            t.people.as_deref()
        })?;
        shared(
            "ros2.predicted_objects_topic",
            &self.predicted_objects_topic,
            |t| Some(&t.predicted),
        )?;
        shared("ros2.markers_topic", &self.markers_topic, |t| {
            t.markers.as_deref()
        })?;
        Ok(robots)
    }

    fn topics_in(&self, namespace: &str, key: &'static str) -> Result<Topics, ConfigError> {
        let ns = name::namespace(namespace)
            .map_err(|_| ConfigError::invalid(key, namespace, "must be a ROS namespace"))?;
        let resolve = |key: &'static str, topic: &str| {
            name::resolve(&ns, topic).map_err(|_| {
                ConfigError::invalid(key, topic, "must be a ROS topic name (docs/ros2.md)")
            })
        };
        let optional = |key, topic: &str| -> Result<Option<String>, ConfigError> {
            if topic.is_empty() {
                Ok(None)
            } else {
                resolve(key, topic).map(Some)
            }
        };
        Ok(Topics {
            tracked: optional("ros2.tracked_objects_topic", &self.tracked_objects_topic)?,
            people: optional("ros2.people_topic", &self.people_topic)?,
            predicted: resolve(
                "ros2.predicted_objects_topic",
                &self.predicted_objects_topic,
            )?,
            markers: optional("ros2.markers_topic", &self.markers_topic)?,
        })
    }

    /// Checks every value's domain.
    pub fn validate(&self) -> Result<(), ConfigError> {
        name::namespace(&self.namespace).map_err(|_| {
            ConfigError::invalid("ros2.namespace", &self.namespace, "must be a ROS namespace")
        })?;
        let topics = &self.robots()?[0];
        if topics.tracked.is_none() && topics.people.is_none() {
            return Err(ConfigError::invalid(
                "ros2.tracked_objects_topic",
                "\"\"",
                "and ros2.people_topic are both empty: the node would read nothing",
            ));
        }
        name::node_name(&self.node_name).map_err(|_| {
            ConfigError::invalid(
                "ros2.node_name",
                &self.node_name,
                "must be one ROS name token",
            )
        })?;
        if !(1..=MAX_PATHS).contains(&self.paths) {
            return Err(ConfigError::invalid(
                "ros2.paths",
                self.paths,
                "must be 1..=10",
            ));
        }
        if !neurosym_proto::keys::valid_model_name(&self.model) {
            return Err(ConfigError::invalid(
                "ros2.model",
                &self.model,
                "must be a model name",
            ));
        }
        ConfigError::positive("ros2.jump_distance_m", self.jump_distance_m)?;
        ConfigError::positive("ros2.marker_lifetime_s", self.marker_lifetime_s)?;
        ConfigError::positive("ros2.log_interval_s", self.log_interval_s)?;
        ConfigError::non_negative("ros2.forecast_interval_s", self.forecast_interval_s)?;
        ConfigError::at_least_one("ros2.qos.depth", self.qos.depth)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // tests may unwrap
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_resolve() -> Result<(), Box<dyn std::error::Error>> {
        let cfg = Ros2Config::default();
        cfg.validate()?;
        assert!(!cfg.enabled);
        let cfg: Ros2Config = toml::from_str(
            "namespace = \"/robot1\"\npeople_topic = \"people\"\ntracked_objects_topic = \"\"\n",
        )?;
        cfg.validate()?;
        let topics = &cfg.robots()?[0];
        assert_eq!(topics.people.as_deref(), Some("/robot1/people"));
        assert_eq!(topics.tracked, None);
        let fleet: Ros2Config = toml::from_str(
            "robot_namespaces = [\"/r1\", \"/r2\"]\npeople_topic = \"people\"\n\
             tracked_objects_topic = \"\"\npredicted_objects_topic = \"predicted\"\n\
             markers_topic = \"markers\"\n",
        )?;
        fleet.validate()?;
        let robots = fleet.robots()?;
        assert_eq!(robots[1].people.as_deref(), Some("/r2/people"));
        assert_eq!(robots[1].predicted, "/r2/predicted");
        Ok(())
    }

    #[test]
    fn bad_values_name_their_key() -> Result<(), Box<dyn std::error::Error>> {
        for (text, key) in [
            ("paths = 11\n", "ros2.paths"),
            ("people_topic = \"a//b\"\n", "ros2.people_topic"),
            ("node_name = \"a/b\"\n", "ros2.node_name"),
            (
                "robot_namespaces = [\"/r1\", \"/r2\"]\n",
                "ros2.tracked_objects_topic",
            ),
            ("jump_distance_m = 0.0\n", "ros2.jump_distance_m"),
            (
                "people_topic = \"\"\ntracked_objects_topic = \"\"\n",
                "ros2.tracked_objects_topic",
            ),
        ] {
            let cfg: Ros2Config = toml::from_str(text)?;
            let err = cfg.validate().expect_err(text).to_string();
            assert!(err.contains(key), "{text}: {err}");
        }
        assert!(toml::from_str::<Ros2Config>("distro = \"iron\"\n").is_err());
        assert!(
            toml::from_str::<Ros2Config>("qos = { durability = \"transient_local\" }\n").is_err()
        );
        Ok(())
    }
}
