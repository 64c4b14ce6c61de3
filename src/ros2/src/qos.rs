//! `Qos`: the QoS of a publisher or subscription, and its chunk in rmw_zenoh's graph tokens
//! (`R:D:H,N:DLs,DLns:LSs,LSns:LV,LVs,LVns`, a value written only where it differs from
//! rmw_zenoh's default).

use serde::{Deserialize, Serialize};

/// Reliability.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Reliability {
    /// Every sample is retransmitted until delivered (the default).
    #[default]
    Reliable,
    /// Samples may be lost.
    BestEffort,
}

/// The QoS this crate declares: keep-last `depth`, volatile, automatic liveliness, no deadline
/// or lifespan (transient-local history is not offered).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Qos {
    /// Reliable or best effort.
    pub reliability: Reliability,
    /// Keep-last depth.
    pub depth: u32,
}

impl Default for Qos {
    /// `QoS(10)`: reliable, volatile, keep-last 10.
    fn default() -> Self {
        Self {
            reliability: Reliability::Reliable,
            depth: 10,
        }
    }
}

/// rmw_zenoh's default keep-last depth (not written in tokens).
const DEFAULT_DEPTH: u32 = 42;

impl Qos {
    /// The token chunk.
    pub fn token(&self) -> String {
        let reliability = match self.reliability {
            Reliability::Reliable => "",
            Reliability::BestEffort => "2",
        };
        let depth = if self.depth == DEFAULT_DEPTH {
            String::new()
        } else {
            self.depth.to_string()
        };
        // Durability volatile, history keep-last, and the infinite deadline, lifespan and
        // automatic liveliness are the defaults: empty slots.
        format!("{reliability}::,{depth}:,:,:,,")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_chunks_of_the_spec() {
        assert_eq!(Qos::default().token(), "::,10:,:,:,,");
        let sensor = Qos {
            reliability: Reliability::BestEffort,
            depth: 5,
        };
        assert_eq!(sensor.token(), "2::,5:,:,:,,");
        let default_depth = Qos {
            depth: 42,
            ..Qos::default()
        };
        assert_eq!(default_depth.token(), "::,:,:,:,,");
    }
}
