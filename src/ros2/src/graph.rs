//! The ROS graph: liveliness tokens that make a node and its topics visible to `ros2 node list` /
//! `ros2 topic list` (`@ros2_lv/…`, every `/` of a name mangled to `%`), and the GIDs derived
//! from them. Delivery does not need them; the graph does.

use crate::qos::Qos;

/// The prefix of every rmw_zenoh liveliness token.
pub const PREFIX: &str = "@ros2_lv";

/// What an entity token declares.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EntityKind {
    /// `MP`.
    Publisher,
    /// `MS`.
    Subscription,
}

impl EntityKind {
    fn tag(self) -> &'static str {
        match self {
            EntityKind::Publisher => "MP",
            EntityKind::Subscription => "MS",
        }
    }
}

/// A node of a zenoh session: where its tokens are rooted.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Node {
    /// `ROS_DOMAIN_ID`.
    pub domain: u32,
    /// The session's zid, as text.
    pub zid: String,
    /// The node's id in its context.
    pub id: u32,
    /// Its namespace (`/` or `/a/b`).
    pub namespace: String,
    /// Its name.
    pub name: String,
}

/// One publisher or subscription of a node.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Entity<'a> {
    /// Publisher or subscription.
    pub kind: EntityKind,
    /// Its id in the node's context (shared with the node's own counter).
    pub id: u32,
    /// The topic's fully qualified name.
    pub topic: &'a str,
    /// The DDS type name.
    pub dds_type: &'a str,
    /// The type-hash chunk.
    pub type_hash: &'a str,
    /// Its QoS.
    pub qos: Qos,
}

/// The default security enclave.
const ENCLAVE: &str = "/";

fn mangle(s: &str) -> String {
    s.replace('/', "%")
}

impl Node {
    fn root(&self, entity: u32, tag: &str) -> String {
        format!(
            "{PREFIX}/{}/{}/{}/{entity}/{tag}/{}/{}/{}",
            self.domain,
            self.zid,
            self.id,
            mangle(ENCLAVE),
            mangle(&self.namespace),
            mangle(&self.name)
        )
    }

    /// The node's own token (`NN`).
    pub fn token(&self) -> String {
        self.root(self.id, "NN")
    }

    /// An entity's token.
    pub fn entity_token(&self, e: &Entity<'_>) -> String {
        format!(
            "{}/{}/{}/{}/{}",
            self.root(e.id, e.kind.tag()),
            mangle(e.topic),
            mangle(e.dds_type),
            mangle(e.type_hash),
            e.qos.token()
        )
    }
}

/// An entity's GID: XXH3-128 of its liveliness token, low 64 bits first, each little-endian.
pub fn gid(token: &str) -> [u8; 16] {
    xxhash_rust::xxh3::xxh3_128(token.as_bytes()).to_le_bytes()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn talker() -> Node {
        Node {
            domain: 2,
            zid: "8b20917502ee955ac4476e0266340d5c".into(),
            id: 0,
            namespace: "/".into(),
            name: "talker".into(),
        }
    }

    #[test]
    fn the_publisher_token_of_rmw_zenohs_design_doc() {
        let hash = "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18";
        let token = talker().entity_token(&Entity {
            kind: EntityKind::Publisher,
            id: 10,
            topic: "/chatter",
            dds_type: "std_msgs::msg::dds_::String_",
            type_hash: hash,
            qos: Qos {
                depth: 7,
                ..Qos::default()
            },
        });
        assert_eq!(
            token,
            format!(
                "@ros2_lv/2/8b20917502ee955ac4476e0266340d5c/0/10/MP/%/%/talker/%chatter/\
                 std_msgs::msg::dds_::String_/{hash}/::,7:,:,:,,"
            )
        );
    }

    #[test]
    fn a_node_token_in_a_namespace() {
        let node = Node {
            namespace: "/robot1".into(),
            ..talker()
        };
        assert_eq!(
            node.token(),
            "@ros2_lv/2/8b20917502ee955ac4476e0266340d5c/0/0/NN/%/%robot1/talker"
        );
    }

    #[test]
    fn gids_differ_per_token_and_are_stable() {
        let a = gid("@ros2_lv/0/z/0/1/MP/%/%/n/%a/t/h/::,10:,:,:,,");
        let b = gid("@ros2_lv/0/z/0/2/MP/%/%/n/%a/t/h/::,10:,:,:,,");
        assert_ne!(a, b);
        assert_eq!(a, gid("@ros2_lv/0/z/0/1/MP/%/%/n/%a/t/h/::,10:,:,:,,"));
        // XXH3-128 of the empty input (xxHash's published test vector).
        assert_eq!(
            u128::from_le_bytes(gid("")),
            0x99aa06d3014798d86001c324468d497f
        );
    }
}
