//! `ServeArgs`: the command-line flags (each also a `NEUROSYM_*` environment variable) that
//! override the service's TOML file, and how they are applied to a [`ServeConfig`].
//!
//! Every flag is optional; its help text states the default and the trade-off.

use std::net::SocketAddr;
use std::num::NonZeroUsize;
use std::path::PathBuf;

use neurosym_core::resample::ShortHistory;
use neurosym_nets::fast::InferenceBackend;

use crate::config::ServeConfig;
use crate::config_error::ConfigError;

/// Command-line flags (and `NEUROSYM_*` variables) that override the TOML file.
///
/// Every flag is optional: an absent flag keeps the file's value (or the default).
#[derive(Debug, Clone, Default, clap::Args)]
pub struct ServeArgs {
    /// TOML file with the service settings (see deploy/server.example.toml); flags and
    /// NEUROSYM_* variables override it.
    #[arg(long, env = "NEUROSYM_SERVE_CONFIG", value_name = "FILE")]
    pub serve_config: Option<PathBuf>,
    /// Folder of *.safetensors model files, polled for new, changed and deleted files
    /// [default: models].
    #[arg(long, env = "NEUROSYM_MODELS_DIR", value_name = "DIR")]
    pub models_dir: Option<PathBuf>,
    /// How often the models folder is scanned, ms. Shorter picks up new models sooner at the
    /// cost of one directory listing per tick [default: 1000].
    #[arg(long, env = "NEUROSYM_POLL_INTERVAL_MS", value_name = "MS")]
    pub poll_interval_ms: Option<u64>,
    /// Model served under the `default` key when its file NAME.safetensors is loaded (else `cv`)
    /// [default: default].
    #[arg(long, env = "NEUROSYM_DEFAULT_MODEL", value_name = "NAME")]
    pub default_model: Option<String>,
    /// Inference worker threads. More serve more scenes in parallel; each forward runs
    /// single-threaded, so more than the number of cores only adds contention
    /// [default: available cores].
    #[arg(long, env = "NEUROSYM_WORKERS", value_name = "N")]
    pub workers: Option<NonZeroUsize>,
    /// Implementation of the SGAN family's forward: fast (dedicated f32 CPU kernels, several
    /// times faster) or candle (the reference; positions differ from fast by ~1e-5 m)
    /// [default: fast].
    #[arg(long, env = "NEUROSYM_INFERENCE", value_name = "BACKEND", value_enum)]
    pub inference: Option<InferenceBackend>,
    /// Pin inference worker i to the i-th allowed core (modulo their number), so workers
    /// neither migrate nor share a core while another idles; Linux only [default: false].
    #[arg(long, env = "NEUROSYM_PIN_WORKERS", value_name = "BOOL", action = clap::ArgAction::Set)]
    pub pin_workers: Option<bool>,
    /// Requests that may wait for a worker. Larger absorbs bursts but lets latency grow under
    /// overload; past it requests get `overloaded` at once [default: 256].
    #[arg(long, env = "NEUROSYM_QUEUE_CAPACITY", value_name = "N")]
    pub queue_capacity: Option<NonZeroUsize>,
    /// Most requests run in one forward pass. Larger raises throughput under load and the
    /// latency of each request in a big batch [default: 32].
    #[arg(long, env = "NEUROSYM_MAX_BATCH", value_name = "N")]
    pub max_batch: Option<NonZeroUsize>,
    /// How long a worker waits for more requests of the same model before running a partial
    /// batch, µs. 0 batches only what is already queued (no added latency when idle); up to
    /// ~1000 trades that latency for fuller batches under load [default: 0].
    #[arg(long, env = "NEUROSYM_MAX_BATCH_WAIT_US", value_name = "US")]
    pub max_batch_wait_us: Option<u64>,
    /// Samples K per agent when a request does not say. More samples cover more futures and
    /// cost proportionally more inference [default: 20].
    #[arg(long, env = "NEUROSYM_DEFAULT_SAMPLES", value_name = "K")]
    pub default_samples: Option<u32>,
    /// Largest accepted payload, bytes; checked before decoding [default: 1048576].
    #[arg(long, env = "NEUROSYM_MAX_PAYLOAD_BYTES", value_name = "BYTES")]
    pub max_payload_bytes: Option<usize>,
    /// Most agents per snapshot. Interaction cost grows with the square of it [default: 256].
    #[arg(long, env = "NEUROSYM_MAX_AGENTS", value_name = "N")]
    pub max_agents: Option<usize>,
    /// Most history points per agent (the resampler reads them all) [default: 1024].
    #[arg(long, env = "NEUROSYM_MAX_HISTORY_POINTS", value_name = "N")]
    pub max_history_points: Option<usize>,
    /// Most static objects per snapshot [default: 256].
    #[arg(long, env = "NEUROSYM_MAX_STATIC_OBJECTS", value_name = "N")]
    pub max_static_objects: Option<usize>,
    /// Most samples K a request may ask for; inference cost grows linearly with K [default: 100].
    #[arg(long, env = "NEUROSYM_MAX_SAMPLES", value_name = "K")]
    pub max_samples: Option<u32>,
    /// Longest horizon a request may ask for, steps (a model may serve less) [default: 64].
    #[arg(long, env = "NEUROSYM_MAX_HORIZON_STEPS", value_name = "STEPS")]
    pub max_horizon_steps: Option<u32>,
    /// How old the newest point of a history may be, seconds. Larger accepts briefly lost
    /// tracks (extrapolated at constant velocity); smaller refuses stale input [default: 1.0].
    #[arg(long, env = "NEUROSYM_MAX_STALENESS", value_name = "SECONDS")]
    pub max_staleness: Option<f64>,
    /// How far a history point may lie after the snapshot stamp (clock skew), seconds
    /// [default: 0.05].
    #[arg(long, env = "NEUROSYM_FUTURE_TOLERANCE", value_name = "SECONDS")]
    pub future_tolerance: Option<f64>,
    /// How histories shorter than a model's window are extended: constant_velocity (plausible
    /// motion, may overshoot on noisy tracks) or replicate (the agent stood still)
    /// [default: constant_velocity].
    #[arg(
        long,
        env = "NEUROSYM_SHORT_HISTORY",
        value_name = "POLICY",
        value_enum
    )]
    pub short_history: Option<ShortHistory>,
    /// `cv` with K > 1: σ of the heading rotation per agent and sample, degrees (tuned on the
    /// ETH/UCY train splits; 0 with --cv-speed-std 0 gives K copies of constant velocity)
    /// [default: 5.0].
    #[arg(long, env = "NEUROSYM_CV_ANGLE_STD_DEG", value_name = "DEG")]
    pub cv_angle_std_deg: Option<f64>,
    /// `cv` with K > 1: σ of the speed factor (mean 1, clamped at 0) per agent and sample
    /// [default: 0.05].
    #[arg(long, env = "NEUROSYM_CV_SPEED_STD", value_name = "STD")]
    pub cv_speed_std: Option<f64>,
    /// Answer container health probes (`neurosym-server probe`) on this address, e.g.
    /// 127.0.0.1:7449; keep it on loopback, the answer is for this container only
    /// [default: none].
    #[arg(long, env = "NEUROSYM_PROBE_LISTEN", value_name = "ADDR")]
    pub probe_listen: Option<SocketAddr>,
    /// Serve Prometheus metrics (`GET /metrics`, OpenMetrics text) on this address, e.g.
    /// 0.0.0.0:9464, for a Prometheus to scrape [default: none, no metrics endpoint].
    #[arg(long, env = "NEUROSYM_METRICS_LISTEN", value_name = "ADDR")]
    pub metrics_listen: Option<SocketAddr>,
    /// Be a ROS 2 node over rmw_zenoh's wire format (docs/ros2.md) [default: false].
    #[arg(long, env = "NEUROSYM_ROS2", value_name = "BOOL")]
    pub ros2: Option<bool>,
    /// The robot's ROS 2 distro: humble, jazzy or kilted [default: jazzy].
    #[arg(long, env = "NEUROSYM_ROS2_DISTRO", value_name = "DISTRO")]
    pub ros2_distro: Option<neurosym_ros2::Distro>,
    /// The ROS 2 domain, as ROS reads it [default: 0].
    #[arg(long, env = "ROS_DOMAIN_ID", value_name = "ID")]
    pub ros2_domain_id: Option<u32>,
    /// The ROS 2 node's namespace [default: /].
    #[arg(long, env = "NEUROSYM_ROS2_NAMESPACE", value_name = "NS")]
    pub ros2_namespace: Option<String>,
}

impl ServeArgs {
    /// The effective configuration: defaults, then the TOML file if given, then these
    /// overrides; validated.
    pub fn load(&self) -> Result<ServeConfig, ConfigError> {
        let mut cfg = match &self.serve_config {
            Some(path) => ServeConfig::from_toml_file(path)?,
            None => ServeConfig::default(),
        };
        self.apply(&mut cfg);
        cfg.validate()?;
        Ok(cfg)
    }

    /// Writes every given override into `cfg`.
    pub fn apply(&self, cfg: &mut ServeConfig) {
        fn set<T: Clone>(target: &mut T, value: &Option<T>) {
            if let Some(v) = value {
                *target = v.clone();
            }
        }
        set(&mut cfg.models_dir, &self.models_dir);
        set(&mut cfg.poll_interval_ms, &self.poll_interval_ms);
        set(&mut cfg.default_model, &self.default_model);
        set(&mut cfg.workers, &self.workers);
        set(&mut cfg.inference, &self.inference);
        set(&mut cfg.pin_workers, &self.pin_workers);
        set(&mut cfg.queue_capacity, &self.queue_capacity);
        set(&mut cfg.max_batch, &self.max_batch);
        set(&mut cfg.max_batch_wait_us, &self.max_batch_wait_us);
        set(&mut cfg.default_samples, &self.default_samples);
        set(&mut cfg.limits.max_payload_bytes, &self.max_payload_bytes);
        set(&mut cfg.limits.max_agents, &self.max_agents);
        set(&mut cfg.limits.max_history_points, &self.max_history_points);
        set(&mut cfg.limits.max_static_objects, &self.max_static_objects);
        set(&mut cfg.limits.max_samples, &self.max_samples);
        set(&mut cfg.limits.max_horizon_steps, &self.max_horizon_steps);
        set(&mut cfg.resample.max_staleness, &self.max_staleness);
        set(&mut cfg.resample.future_tolerance, &self.future_tolerance);
        set(&mut cfg.resample.short_history, &self.short_history);
        set(&mut cfg.cv.angle_std_deg, &self.cv_angle_std_deg);
        set(&mut cfg.cv.speed_std, &self.cv_speed_std);
        set(&mut cfg.ros2.enabled, &self.ros2);
        set(&mut cfg.ros2.distro, &self.ros2_distro);
        set(&mut cfg.ros2.domain_id, &self.ros2_domain_id);
        set(&mut cfg.ros2.namespace, &self.ros2_namespace);
        if self.probe_listen.is_some() {
            cfg.probe_listen = self.probe_listen;
        }
        if self.metrics_listen.is_some() {
            cfg.metrics_listen = self.metrics_listen;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flags_override_the_file_and_keep_the_rest() -> Result<(), Box<dyn std::error::Error>> {
        let mut cfg: ServeConfig = toml::from_str("workers = 3\n[limits]\nmax_agents = 10\n")?;
        let args = ServeArgs {
            workers: NonZeroUsize::new(1),
            max_samples: Some(5),
            default_samples: Some(5),
            ros2: Some(true),
            ros2_domain_id: Some(4),
            ..ServeArgs::default()
        };
        args.apply(&mut cfg);
        assert_eq!(
            (
                cfg.workers.get(),
                cfg.limits.max_samples,
                cfg.limits.max_agents
            ),
            (1, 5, 10)
        );
        assert!(cfg.ros2.enabled);
        assert_eq!(cfg.ros2.domain_id, 4);
        cfg.validate()?;
        Ok(())
    }

    #[test]
    fn short_history_policies_parse() {
        #[derive(clap::Parser)]
        struct Cli {
            #[command(flatten)]
            serve: ServeArgs,
        }
        let parse = |policy: &str| {
            <Cli as clap::Parser>::try_parse_from(["neurosym-server", "--short-history", policy])
                .map(|cli| cli.serve.short_history)
        };
        assert_eq!(
            parse("constant-velocity").ok(),
            Some(Some(ShortHistory::ConstantVelocity))
        );
        assert_eq!(
            parse("constant_velocity").ok(),
            Some(Some(ShortHistory::ConstantVelocity))
        );
        assert_eq!(parse("replicate").ok(), Some(Some(ShortHistory::Replicate)));
        assert!(parse("nope").is_err());
    }
}
