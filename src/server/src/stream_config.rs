//! `StreamConfig`: the `[stream]` table of the service configuration (the streaming mode).

use std::num::NonZeroUsize;

use serde::{Deserialize, Serialize};

use crate::config_error::ConfigError;

/// Settings of the streaming mode (`neurosym/v1/observe/<stream>` in,
/// `neurosym/v1/forecast/<stream>` out). Every field has a default.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StreamConfig {
    /// Subscribe to observations at all. Off: frames are ignored (not counted).
    pub enabled: bool,
    /// Most streams tracked at once; a frame of a further stream is refused `overloaded`.
    pub max_streams: usize,
    /// Most agents tracked in one stream (seen ones plus unseen ones not yet dropped); a frame
    /// that would exceed it is refused `bad_request`.
    pub max_agents: usize,
    /// Most bytes all histories may hold (estimated); a frame that would exceed it is refused
    /// `overloaded`. Bounds memory whatever the senders do.
    pub max_memory_bytes: usize,
    /// Seconds of history kept per agent (stream time): points older than the frame's stamp
    /// minus this are dropped. Must cover the window of the models streams use
    /// (`(obs_len - 1) · time_step`, 2.8 s for the shipped models), else every forecast warns
    /// `short_history`.
    pub history_s: f64,
    /// Most points kept per agent (the newest), whatever the frame rate.
    pub max_points_per_agent: usize,
    /// An agent not seen for this many seconds of stream time is dropped with its history.
    pub agent_timeout_s: f64,
    /// A stream without a frame for this many seconds (wall clock) is dropped with its history.
    pub idle_timeout_s: f64,
    /// Least stream time between two forecasts of a stream, seconds; 0 forecasts every frame.
    pub forecast_interval_s: f64,
    /// Frames received but not yet read; past it, the oldest waiting frame is dropped (and
    /// counted) for the new one, so a slow server reads fresh frames, never an unbounded queue.
    pub inbox_capacity: NonZeroUsize,
}

impl Default for StreamConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            max_streams: 64,
            max_agents: 512,
            max_memory_bytes: 64 << 20,
            history_s: 8.0,
            max_points_per_agent: 256,
            agent_timeout_s: 2.0,
            idle_timeout_s: 60.0,
            forecast_interval_s: 0.0,
            inbox_capacity: NonZeroUsize::new(256).expect("256 is not zero"),
        }
    }
}

impl StreamConfig {
    /// Checks every value's domain.
    pub fn validate(&self) -> Result<(), ConfigError> {
        ConfigError::at_least_one("stream.max_streams", self.max_streams)?;
        ConfigError::at_least_one("stream.max_agents", self.max_agents)?;
        ConfigError::at_least_one("stream.max_memory_bytes", self.max_memory_bytes)?;
        ConfigError::at_least_one("stream.max_points_per_agent", self.max_points_per_agent)?;
        ConfigError::positive("stream.history_s", self.history_s)?;
        ConfigError::positive("stream.agent_timeout_s", self.agent_timeout_s)?;
        ConfigError::positive("stream.idle_timeout_s", self.idle_timeout_s)?;
        ConfigError::non_negative("stream.forecast_interval_s", self.forecast_interval_s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_bad_values_are_named() -> Result<(), Box<dyn std::error::Error>> {
        StreamConfig::default().validate()?;
        let cfg: StreamConfig = toml::from_str("history_s = 0.0\n")?;
        let err = cfg.validate().expect_err("zero history");
        assert!(err.to_string().contains("stream.history_s"), "{err}");
        let cfg: StreamConfig = toml::from_str("forecast_interval_s = -1.0\n")?;
        assert!(cfg.validate().is_err());
        assert!(toml::from_str::<StreamConfig>("inbox_capacity = 0\n").is_err());
        Ok(())
    }
}
