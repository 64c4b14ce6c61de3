//! `builtin_interfaces` and `std_msgs/Header`: stamps, durations and the header of every message.

use serde::{Deserialize, Serialize};

/// `builtin_interfaces/msg/Time`: seconds and nanoseconds since the epoch of the stamp's clock.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Time {
    /// Whole seconds.
    pub sec: i32,
    /// Nanoseconds past `sec`, below 10⁹.
    pub nanosec: u32,
}

/// Nanoseconds in a second.
const NANOS: f64 = 1e9;

impl Time {
    /// The stamp in seconds.
    pub fn seconds(self) -> f64 {
        f64::from(self.sec) + f64::from(self.nanosec) / NANOS
    }
}

/// `builtin_interfaces/msg/Duration`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Duration {
    /// Whole seconds.
    pub sec: i32,
    /// Nanoseconds past `sec`, below 10⁹.
    pub nanosec: u32,
}

impl Duration {
    /// The duration of `seconds` (≥ 0), rounded to the nanosecond.
    pub fn from_seconds(seconds: f64) -> Self {
        let nanos = (seconds.max(0.0) * NANOS).round() as i64;
        Self {
            sec: i32::try_from(nanos / 1_000_000_000).unwrap_or(i32::MAX),
            nanosec: (nanos % 1_000_000_000) as u32,
        }
    }
}

/// `std_msgs/msg/Header`.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Header {
    /// When the data was taken.
    pub stamp: Time,
    /// The coordinate frame of the data.
    pub frame_id: String,
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // tests may unwrap
mod tests {
    use super::*;

    #[test]
    fn a_duration_keeps_its_nanoseconds() {
        assert_eq!(
            Duration::from_seconds(0.4),
            Duration {
                sec: 0,
                nanosec: 400_000_000
            }
        );
        assert_eq!(
            Duration::from_seconds(2.5),
            Duration {
                sec: 2,
                nanosec: 500_000_000
            }
        );
    }

    #[test]
    fn a_stamp_in_seconds() {
        let t = Time {
            sec: 1_700_000_000,
            nanosec: 250_000_000,
        };
        assert!((t.seconds() - 1_700_000_000.25).abs() < 1e-6);
    }
}
