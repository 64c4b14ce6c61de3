//! `NodePlan`: what the node declares: its input topics (per robot), its outputs (per robot,
//! each with its GID), and the graph tokens of the node and of every entity, numbered as
//! rmw_zenoh numbers them (the node 0, then its entities in declaration order).

use neurosym_ros2::graph::{Entity, EntityKind, Node, gid};
use neurosym_ros2::msg::predicted::PredictedObjects;
use neurosym_ros2::msg::visualization::MarkerArray;
use neurosym_ros2::qos::Qos;
use neurosym_ros2::{RosType, key};

use crate::config_error::ConfigError;
use crate::ros2::input::InputKind;
use crate::ros2::outbox::{Output, RobotOutputs};
use crate::ros2::topic::InputTopic;
use crate::ros2_config::Ros2Config;

/// Everything the node declares.
#[derive(Debug)]
pub struct NodePlan {
    /// Input topics; each names its robot (an index into `outputs`).
    pub inputs: Vec<InputTopic>,
    /// Every robot's outputs.
    pub outputs: Vec<RobotOutputs>,
    /// Liveliness tokens: the node's, then its entities'.
    pub tokens: Vec<String>,
}

struct Tokens {
    node: Node,
    qos: Qos,
    tokens: Vec<String>,
}

impl Tokens {
    fn entity(&mut self, kind: EntityKind, topic: &str, dds_type: &str, type_hash: &str) -> String {
        let token = self.node.entity_token(&Entity {
            kind,
            id: u32::try_from(self.tokens.len()).unwrap_or(u32::MAX),
            topic,
            dds_type,
            type_hash,
            qos: self.qos,
        });
        self.tokens.push(token.clone());
        token
    }

    fn output<T: RosType>(&mut self, cfg: &Ros2Config, fqn: &str) -> Output {
        let hash = cfg.distro.type_hash::<T>();
        let token = self.entity(EntityKind::Publisher, fqn, &T::dds_name(), hash);
        Output::new(
            key::topic_key::<T>(cfg.domain_id, fqn, cfg.distro),
            gid(&token),
        )
    }
}

impl NodePlan {
    /// The plan of `cfg` for the session `zid`.
    pub fn new(cfg: &Ros2Config, zid: String) -> Result<Self, ConfigError> {
        let node = Node {
            domain: cfg.domain_id,
            zid,
            id: 0,
            namespace: cfg.namespace.clone(),
            name: cfg.node_name.clone(),
        };
        let mut tokens = Tokens {
            tokens: vec![node.token()],
            node,
            qos: cfg.qos,
        };
        let robots = cfg.robots()?;
        let mut inputs = Vec::new();
        for (robot, topics) in robots.iter().enumerate() {
            let named = [
                (InputKind::TrackedObjects, &topics.tracked),
                (InputKind::People, &topics.people),
            ];
            for (kind, fqn) in named {
                if let Some(fqn) = fqn {
                    let t = InputTopic::new(kind, fqn.clone(), robot, cfg.domain_id, cfg.distro);
                    tokens.entity(EntityKind::Subscription, &t.fqn, &t.dds, t.hash);
                    inputs.push(t);
                }
            }
        }
        let outputs = robots
            .iter()
            .map(|topics| RobotOutputs {
                predicted: tokens.output::<PredictedObjects>(cfg, &topics.predicted),
                markers: topics
                    .markers
                    .as_deref()
                    .map(|fqn| tokens.output::<MarkerArray>(cfg, fqn)),
            })
            .collect();
        Ok(Self {
            inputs,
            outputs,
            tokens: tokens.tokens,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_fleet_gets_its_inputs_outputs_and_tokens_in_order() -> Result<(), ConfigError> {
        let cfg = Ros2Config {
            robot_namespaces: vec!["/r1".into(), "/r2".into()],
            tracked_objects_topic: String::new(),
            people_topic: "people".into(),
            predicted_objects_topic: "predicted".into(),
            markers_topic: String::new(),
            ..Ros2Config::default()
        };
        let plan = NodePlan::new(&cfg, "z".into())?;
        let fqns: Vec<(&str, usize)> = plan
            .inputs
            .iter()
            .map(|t| (t.fqn.as_str(), t.robot))
            .collect();
        assert_eq!(fqns, [("/r1/people", 0), ("/r2/people", 1)]);
        assert_eq!(plan.outputs.len(), 2);
        assert!(plan.outputs[1].predicted.key.starts_with(
            "0/r2/predicted/autoware_perception_msgs::msg::dds_::PredictedObjects_/RIHS01_"
        ));
        assert_eq!(plan.tokens.len(), 5);
        assert!(plan.tokens[0].ends_with("/0/0/NN/%/%/neurosym"));
        assert!(plan.tokens[4].contains("/0/4/MP/%/%/neurosym/%r2%predicted/"));
        assert_ne!(plan.outputs[0].predicted.gid, plan.outputs[1].predicted.gid);
        Ok(())
    }
}
