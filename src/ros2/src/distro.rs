//! `Distro`: which ROS 2 release the robot runs, which decides the type-hash chunk of every key.

use serde::{Deserialize, Serialize};

use crate::ros_type::RosType;

/// What Humble's rmw_zenoh writes where later releases write the type hash.
pub const NO_TYPE_HASH: &str = "TypeHashNotSupported";

/// A ROS 2 distribution with rmw_zenoh (Humble ≥ 0.1.2, Jazzy ≥ 0.2.5, Kilted: the attachment
/// format of this crate).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Distro {
    /// Humble Hawksbill: no type hashes.
    Humble,
    /// Jazzy Jalisco: RIHS01 hashes.
    #[default]
    Jazzy,
    /// Kilted Kaiju (rmw_zenoh Tier 1): RIHS01 hashes.
    Kilted,
}

impl std::str::FromStr for Distro {
    type Err = String;

    /// `humble`, `jazzy` or `kilted`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "humble" => Ok(Distro::Humble),
            "jazzy" => Ok(Distro::Jazzy),
            "kilted" => Ok(Distro::Kilted),
            other => Err(format!("`{other}` is not humble, jazzy or kilted")),
        }
    }
}

impl Distro {
    /// The type-hash chunk of `T`'s keys and tokens.
    pub fn type_hash<T: RosType>(self) -> &'static str {
        match self {
            Distro::Humble => NO_TYPE_HASH,
            Distro::Jazzy | Distro::Kilted => T::HASH,
        }
    }

    /// Whether `chunk` is a type hash this distro's peers write for `T`.
    pub fn accepts_hash<T: RosType>(self, chunk: &str) -> bool {
        chunk == self.type_hash::<T>()
    }
}
