//! `ServeConfig`: every service setting, read from a TOML file (overridden by CLI flags or
//! `NEUROSYM_*` environment variables through [`ServeArgs`](crate::serve_args::ServeArgs)).
//!
//! Precedence, lowest first: built-in defaults, the TOML file (`--serve-config`), environment
//! variables, flags. `deploy/server.example.toml` lists every key with its default.

use std::net::SocketAddr;
use std::num::NonZeroUsize;
use std::path::{Path, PathBuf};

use neurosym_core::modes::{ClusterRule, ClusterSpace, ModeConfig, Representative};
use neurosym_core::resample::{ResamplePolicy, ShortHistory};
use neurosym_nets::fast::InferenceBackend;
use serde::{Deserialize, Serialize};

use crate::config_error::ConfigError;
use crate::ros2_config::Ros2Config;
use crate::stream_config::StreamConfig;

/// The service configuration. Every field has a default, so an empty TOML file is valid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ServeConfig {
    /// Folder of `*.safetensors` model files, watched for changes (relative to the cwd).
    pub models_dir: PathBuf,
    /// How often the models folder is scanned, milliseconds.
    pub poll_interval_ms: u64,
    /// Model that the `default` key serves when its file (`<default_model>.safetensors`) is
    /// loaded; otherwise `default` serves `cv`.
    pub default_model: String,
    /// Inference worker threads (each runs one batch at a time); 0 does not parse.
    pub workers: NonZeroUsize,
    /// Which implementation serves the SGAN family: `fast` (the dedicated CPU path) or `candle`
    /// (the reference forward); other model kinds have one implementation.
    pub inference: InferenceBackend,
    /// Pin worker `i` to the `i`-th core the process may run on (modulo their number), so
    /// the workers neither migrate nor pile onto one core (Linux; elsewhere ignored).
    pub pin_workers: bool,
    /// Requests that may wait for a worker; past it, requests are answered `overloaded`.
    pub queue_capacity: NonZeroUsize,
    /// Most requests run in one forward pass.
    pub max_batch: NonZeroUsize,
    /// How long a worker waits for more requests of the same model before running a batch
    /// that is not full, microseconds. 0: batch only what is already queued.
    pub max_batch_wait_us: u64,
    /// Samples K per agent when the request does not say.
    pub default_samples: u32,
    /// Request limits.
    pub limits: Limits,
    /// How histories are resampled to a model's step.
    pub resample: ResampleConfig,
    /// The built-in constant-velocity model `cv`.
    pub cv: CvConfig,
    /// Where to answer container health probes (`neurosym-server probe`), e.g.
    /// `127.0.0.1:7449`; none by default (a fixed port would collide between replicas sharing a
    /// network namespace).
    pub probe_listen: Option<SocketAddr>,
    /// Where to serve Prometheus metrics (`GET /metrics`), e.g. `0.0.0.0:9464`; none by
    /// default.
    pub metrics_listen: Option<SocketAddr>,
    /// The streaming mode (`[stream]`).
    pub stream: StreamConfig,
    /// The ROS 2 interface (`[ros2]`; off by default).
    pub ros2: Ros2Config,
    /// How per-person modes are reduced from joint draws (`[modes]`).
    pub modes: ModesConfig,
}

/// How per-person modes are made (`[modes]`; docs/protocol.md, "Modes").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ModesConfig {
    /// Joint draws M a request's modes are reduced from when it does not say (`options.draws`);
    /// a value above `limits.max_samples` serves as that limit.
    pub draws: u32,
    /// How each person's draws are grouped.
    pub rule: ClusterRule,
    /// What the grouping's distances look at.
    pub space: ClusterSpace,
    /// Which path stands for a group.
    pub representative: Representative,
}

impl Default for ModesConfig {
    fn default() -> Self {
        let reduction = ModeConfig::default();
        Self {
            draws: 200,
            rule: reduction.rule,
            space: reduction.space,
            representative: reduction.representative,
        }
    }
}

impl ModesConfig {
    /// The reduction to `k` modes.
    pub fn reduction(&self, k: usize) -> ModeConfig {
        ModeConfig {
            k,
            rule: self.rule,
            space: self.space,
            representative: self.representative,
        }
    }
}

impl Default for ServeConfig {
    fn default() -> Self {
        Self {
            models_dir: PathBuf::from("models"),
            poll_interval_ms: 1000,
            default_model: "default".into(),
            workers: std::thread::available_parallelism().unwrap_or(NonZeroUsize::MIN),
            inference: InferenceBackend::default(),
            pin_workers: false,
            queue_capacity: NonZeroUsize::new(256).expect("256 is not zero"),
            max_batch: NonZeroUsize::new(32).expect("32 is not zero"),
            max_batch_wait_us: 0,
            default_samples: 20,
            limits: Limits::default(),
            resample: ResampleConfig::default(),
            cv: CvConfig::default(),
            probe_listen: None,
            metrics_listen: None,
            stream: StreamConfig::default(),
            ros2: Ros2Config::default(),
            modes: ModesConfig::default(),
        }
    }
}

/// Limits on one request. Each is named in the `bad_request` message when exceeded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Limits {
    /// Largest payload, bytes; larger ones get `payload_too_large` before decoding.
    pub max_payload_bytes: usize,
    /// Most agents in one snapshot.
    pub max_agents: usize,
    /// Most history points of one agent.
    pub max_history_points: usize,
    /// Most static objects in one snapshot.
    pub max_static_objects: usize,
    /// Most samples K per agent, and most joint draws M of a request's modes.
    pub max_samples: u32,
    /// Most per-person modes K a request may ask for (`options.modes`).
    pub max_modes: u32,
    /// Longest horizon in steps (a model may serve less).
    pub max_horizon_steps: u32,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            max_payload_bytes: neurosym_proto::DEFAULT_MAX_PAYLOAD_BYTES,
            max_agents: 512,
            max_history_points: 1024,
            max_static_objects: 256,
            max_samples: 500,
            max_modes: 20,
            max_horizon_steps: 64,
        }
    }
}

/// Resampling tolerances and the short-history policy (see `neurosym_core::resample`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ResampleConfig {
    /// How old the newest point of a history may be at the snapshot stamp, seconds; the gap is
    /// extrapolated at constant velocity. Older is `bad_request`.
    pub max_staleness: f64,
    /// How far a point may lie after the stamp (clock skew), seconds. Later is `bad_request`.
    pub future_tolerance: f64,
    /// How a history shorter than the model's window is extended: `constant_velocity`
    /// (backwards at the oldest velocity) or `replicate` (repeat the oldest point).
    pub short_history: ShortHistory,
}

impl Default for ResampleConfig {
    fn default() -> Self {
        let p = ResamplePolicy::default();
        Self {
            max_staleness: p.max_staleness,
            future_tolerance: p.future_tolerance,
            short_history: p.short_history,
        }
    }
}

impl ResampleConfig {
    /// The core resampling policy.
    pub fn policy(&self) -> ResamplePolicy {
        ResamplePolicy {
            max_staleness: self.max_staleness,
            future_tolerance: self.future_tolerance,
            short_history: self.short_history,
        }
    }
}

/// The built-in constant-velocity model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CvConfig {
    /// Seconds per step.
    pub time_step: f64,
    /// Observed frames (only the last two move the forecast; more make the resampler check them).
    pub obs_len: usize,
    /// Default and longest horizon, steps.
    pub horizon: usize,
    /// Sample spread when K > 1: σ of the heading rotation per agent and sample, degrees.
    /// The default was chosen on the ETH/UCY train splits (scene protocol, pred 12; docs/results.md).
    pub angle_std_deg: f64,
    /// Sample spread when K > 1: σ of the speed factor (mean 1, clamped at 0) per agent and sample.
    pub speed_std: f64,
}

impl Default for CvConfig {
    fn default() -> Self {
        let spread = neurosym_core::cv::ConstantVelocity::default();
        Self {
            time_step: 0.4,
            obs_len: 8,
            horizon: 12,
            angle_std_deg: spread.angle_std_deg,
            speed_std: spread.speed_std,
        }
    }
}

impl CvConfig {
    /// The sample spread as the core model.
    pub fn spread(&self) -> neurosym_core::cv::ConstantVelocity {
        neurosym_core::cv::ConstantVelocity {
            angle_std_deg: self.angle_std_deg,
            speed_std: self.speed_std,
        }
    }
}

impl ServeConfig {
    /// Reads a TOML file; missing keys take their defaults, unknown keys are refused.
    pub fn from_toml_file(path: &Path) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        toml::from_str(&text).map_err(|source| ConfigError::Parse {
            path: path.to_path_buf(),
            source: Box::new(source),
        })
    }

    /// The poll interval as a duration.
    pub fn poll_interval(&self) -> std::time::Duration {
        std::time::Duration::from_millis(self.poll_interval_ms)
    }

    /// The batch wait as a duration.
    pub fn max_batch_wait(&self) -> std::time::Duration {
        std::time::Duration::from_micros(self.max_batch_wait_us)
    }

    /// Checks every value's domain.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let l = &self.limits;
        let r = &self.resample;
        ConfigError::at_least_one("poll_interval_ms", self.poll_interval_ms)?;
        ConfigError::check(
            neurosym_proto::keys::valid_model_name(&self.default_model),
            "default_model",
            &self.default_model,
            "must be a model name (one key chunk without / * $ ? #)",
        )?;
        ConfigError::at_least_one("default_samples", self.default_samples)?;
        ConfigError::check(
            self.default_samples <= l.max_samples,
            "default_samples",
            self.default_samples,
            "must not exceed limits.max_samples",
        )?;
        ConfigError::at_least_one("limits.max_payload_bytes", l.max_payload_bytes)?;
        ConfigError::at_least_one("limits.max_agents", l.max_agents)?;
        ConfigError::at_least_one("limits.max_history_points", l.max_history_points)?;
        ConfigError::at_least_one("limits.max_samples", l.max_samples)?;
        ConfigError::at_least_one("limits.max_modes", l.max_modes)?;
        ConfigError::at_least_one("modes.draws", self.modes.draws)?;
        ConfigError::at_least_one("limits.max_horizon_steps", l.max_horizon_steps)?;
        ConfigError::non_negative("resample.max_staleness", r.max_staleness)?;
        ConfigError::non_negative("resample.future_tolerance", r.future_tolerance)?;
        ConfigError::positive("cv.time_step", self.cv.time_step)?;
        ConfigError::check(
            self.cv.obs_len >= 2,
            "cv.obs_len",
            self.cv.obs_len,
            "must be at least 2",
        )?;
        ConfigError::at_least_one("cv.horizon", self.cv.horizon)?;
        ConfigError::non_negative("cv.angle_std_deg", self.cv.angle_std_deg)?;
        ConfigError::non_negative("cv.speed_std", self.cv.speed_std)?;
        self.stream.validate()?;
        self.ros2.validate()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn empty_toml_is_the_default() -> Result<(), Box<dyn std::error::Error>> {
        let cfg: ServeConfig = toml::from_str("")?;
        assert_eq!(cfg, ServeConfig::default());
        cfg.validate()?;
        Ok(())
    }

    #[test]
    fn partial_tables_keep_other_defaults() -> Result<(), Box<dyn std::error::Error>> {
        let cfg: ServeConfig = toml::from_str(
            "workers = 3\n[limits]\nmax_agents = 10\n[resample]\nshort_history = \"replicate\"\n",
        )?;
        assert_eq!((cfg.workers.get(), cfg.limits.max_agents), (3, 10));
        assert_eq!(cfg.limits.max_samples, Limits::default().max_samples);
        assert_eq!(cfg.resample.short_history, ShortHistory::Replicate);
        cfg.validate()?;
        Ok(())
    }

    #[test]
    fn unknown_keys_and_bad_values_are_refused() {
        assert!(toml::from_str::<ServeConfig>("wokers = 3").is_err());
        // Counts that must be at least 1 are `NonZeroUsize`: 0 does not parse.
        let err = toml::from_str::<ServeConfig>("queue_capacity = 0").expect_err("zero capacity");
        assert!(err.to_string().contains("queue_capacity"), "{err}");
    }

    #[test]
    fn cv_spread_is_read_and_checked() -> Result<(), Box<dyn std::error::Error>> {
        let cfg: ServeConfig = toml::from_str("[cv]\nangle_std_deg = 7.5\nspeed_std = 0.2\n")?;
        assert_eq!((cfg.cv.angle_std_deg, cfg.cv.speed_std), (7.5, 0.2));
        assert_eq!(cfg.cv.horizon, CvConfig::default().horizon);
        cfg.validate()?;
        let bad: ServeConfig = toml::from_str("[cv]\nspeed_std = -0.1\n")?;
        let err = bad.validate().expect_err("negative spread");
        assert!(err.to_string().contains("cv.speed_std"), "{err}");
        Ok(())
    }

    #[test]
    fn example_file_parses() -> Result<(), Box<dyn std::error::Error>> {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../deploy/server.example.toml");
        let cfg = ServeConfig::from_toml_file(&path)?;
        cfg.validate()?;
        Ok(())
    }
}
