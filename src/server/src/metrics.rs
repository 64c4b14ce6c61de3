//! `Metrics`: the replica's Prometheus series (`prometheus-client`), rendered by
//! [`Metrics::render`] for the `/metrics` endpoint (`crate::metrics_http`).
//!
//! Counters and histograms are updated on the request path next to
//! [`ServerStats`](crate::stats::ServerStats) (atomics; a family's label lookup is a read lock
//! and a hash). The state that only matters when scraped (queue depth, loaded models, health)
//! is read at scrape time through a [`LiveState`] callback, so it cannot go stale. Every
//! series is listed in docs/operations.md ("Metrics").
//!
//! Label cardinality is bounded: `model` is a name that was loaded (or `default`) when the
//! request was accepted, `""` for requests refused before a model was resolved; `code` is
//! `ok` or one of the protocol's error codes.

use std::fmt;
use std::sync::{Arc, OnceLock};

use neurosym_proto::{ErrorCode, HealthStatus};
use prometheus_client::collector::Collector;
use prometheus_client::encoding::{DescriptorEncoder, EncodeLabelSet, EncodeMetric};
use prometheus_client::metrics::MetricType;
use prometheus_client::metrics::counter::Counter;
use prometheus_client::metrics::family::Family;
use prometheus_client::metrics::gauge::ConstGauge;
use prometheus_client::metrics::histogram::{Histogram, exponential_buckets};
use prometheus_client::registry::Registry;

use crate::reload_result::ReloadResult;

/// Content type of [`Metrics::render`]'s text.
pub const CONTENT_TYPE: &str = "application/openmetrics-text; version=1.0.0; charset=utf-8";

/// Labels of `neurosym_requests_total`.
#[derive(Debug, Clone, Hash, PartialEq, Eq, EncodeLabelSet)]
struct RequestLabels {
    model: String,
    code: &'static str,
}

/// Labels of `neurosym_ros2_inputs_total`.
#[derive(Debug, Clone, Hash, PartialEq, Eq, EncodeLabelSet)]
struct Ros2Labels {
    topic: String,
    outcome: &'static str,
}

/// Labels of the per-model histograms.
#[derive(Debug, Clone, Hash, PartialEq, Eq, EncodeLabelSet)]
struct ModelLabels {
    model: String,
}

/// Labels of `neurosym_model_reload_total`.
#[derive(Debug, Clone, Hash, PartialEq, Eq, EncodeLabelSet)]
struct ReloadLabels {
    result: &'static str,
}

/// Labels of `neurosym_model_info`.
#[derive(Debug, Clone, Hash, PartialEq, Eq, EncodeLabelSet)]
struct ModelInfoLabels {
    model: String,
    version: String,
    architecture: String,
}

/// Labels of `neurosym_health_state`.
#[derive(Debug, Clone, Hash, PartialEq, Eq, EncodeLabelSet)]
struct StateLabels {
    state: &'static str,
}

/// A loaded model, as `neurosym_model_info` shows it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ModelInfo {
    /// The model's name.
    pub name: String,
    /// Its version.
    pub version: String,
    /// Its architecture.
    pub architecture: String,
}

/// What a scrape reads from the running service.
#[derive(Debug, Clone, PartialEq)]
pub struct Live {
    /// Requests waiting now.
    pub queue_depth: usize,
    /// The queue's capacity.
    pub queue_capacity: usize,
    /// The replica's health.
    pub status: HealthStatus,
    /// The models loaded now.
    pub models: Vec<ModelInfo>,
}

impl Live {
    /// The state of a service that has stopped: draining, nothing queued, no models.
    pub fn gone() -> Self {
        Self {
            queue_depth: 0,
            queue_capacity: 0,
            status: HealthStatus::Draining,
            models: Vec::new(),
        }
    }
}

/// The callback a scrape reads [`Live`] from.
pub type LiveState = Arc<dyn Fn() -> Live + Send + Sync>;

type HistogramFamily = Family<ModelLabels, Histogram, fn() -> Histogram>;

fn latency_histogram() -> Histogram {
    // 50 µs to ~3.3 s.
    Histogram::new(exponential_buckets(0.000_05, 2.0, 17))
}

fn batch_histogram() -> Histogram {
    // 1, 2, 4, ... 256 requests.
    Histogram::new(exponential_buckets(1.0, 2.0, 9))
}

/// The replica's series. See the module docs.
pub struct Metrics {
    registry: Registry,
    requests: Family<RequestLabels, Counter>,
    queue_wait: HistogramFamily,
    forward: HistogramFamily,
    total: HistogramFamily,
    batch_size: HistogramFamily,
    reloads: Family<ReloadLabels, Counter>,
    ros2: Family<Ros2Labels, Counter>,
    live: Arc<OnceLock<LiveState>>,
}

impl fmt::Debug for Metrics {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Metrics").finish_non_exhaustive()
    }
}

impl Default for Metrics {
    fn default() -> Self {
        Self::new()
    }
}

impl Metrics {
    /// Every series registered, at zero; the scrape-time state is empty until
    /// [`Metrics::set_live`].
    pub fn new() -> Self {
        let mut registry = Registry::with_prefix("neurosym");
        let requests = Family::<RequestLabels, Counter>::default();
        registry.register(
            "requests",
            "Predict requests answered, by model and reply code (ok or the error code)",
            requests.clone(),
        );
        let family = || HistogramFamily::new_with_constructor(latency_histogram as fn() -> _);
        let (queue_wait, forward, total) = (family(), family(), family());
        registry.register(
            "queue_wait_seconds",
            "Time forecasts waited from arrival to a worker taking them, by model",
            queue_wait.clone(),
        );
        registry.register(
            "forward_seconds",
            "Time of each forward pass (one value per batch), by model",
            forward.clone(),
        );
        registry.register(
            "request_duration_seconds",
            "Time from a forecast's arrival to its reply being sent, by model",
            total.clone(),
        );
        let batch_size = HistogramFamily::new_with_constructor(batch_histogram as fn() -> _);
        registry.register(
            "batch_size",
            "Requests per forward pass, by model",
            batch_size.clone(),
        );
        let reloads = Family::<ReloadLabels, Counter>::default();
        registry.register(
            "model_reload",
            "Model-file events: ok (loaded), error (rejected), unloaded (file deleted)",
            reloads.clone(),
        );
        let ros2 = Family::<Ros2Labels, Counter>::default();
        registry.register(
            "ros2_inputs",
            "ROS 2 input messages (received, accepted, or the cause they were refused for) and \
             objects left out (unknown_label, bad_value), by input topic",
            ros2.clone(),
        );
        let live = Arc::new(OnceLock::new());
        registry.register_collector(Box::new(LiveCollector { live: live.clone() }));
        Self {
            registry,
            requests,
            queue_wait,
            forward,
            total,
            batch_size,
            reloads,
            ros2,
            live,
        }
    }

    /// Sets where scrapes read the queue, the models and the health from (once; later calls
    /// are ignored).
    pub fn set_live(&self, live: LiveState) {
        let _ = self.live.set(live);
    }

    /// Counts `n` ROS 2 inputs of `topic` (`tracked_objects` or `people`) with `outcome`.
    pub fn record_ros2(&self, topic: &str, outcome: &'static str, n: u64) {
        self.ros2
            .get_or_create(&Ros2Labels {
                topic: topic.to_string(),
                outcome,
            })
            .inc_by(n);
    }

    /// Counts one answered request of `model` (`""` before a model was resolved).
    pub fn record_outcome(&self, model: &str, code: Option<ErrorCode>) {
        let labels = RequestLabels {
            model: model.to_owned(),
            code: code.map_or("ok", ErrorCode::as_str),
        };
        self.requests.get_or_create(&labels).inc();
    }

    /// Records one forecast's total and queue latencies, µs.
    pub fn record_request(&self, model: &str, total_us: u64, queue_us: u64) {
        let labels = ModelLabels {
            model: model.to_owned(),
        };
        self.total.get_or_create(&labels).observe(seconds(total_us));
        self.queue_wait
            .get_or_create(&labels)
            .observe(seconds(queue_us));
    }

    /// Records one forward pass of `size` requests of `model`.
    pub fn record_batch(&self, model: &str, size: usize, inference_us: u64) {
        let labels = ModelLabels {
            model: model.to_owned(),
        };
        self.forward
            .get_or_create(&labels)
            .observe(seconds(inference_us));
        self.batch_size.get_or_create(&labels).observe(size as f64);
    }

    /// Counts one model-file event.
    pub fn record_reload(&self, result: ReloadResult) {
        let result = match result {
            ReloadResult::Ok => "ok",
            ReloadResult::Error => "error",
            ReloadResult::Unloaded => "unloaded",
        };
        self.reloads.get_or_create(&ReloadLabels { result }).inc();
    }

    /// Every series in the OpenMetrics text format ([`CONTENT_TYPE`]).
    pub fn render(&self) -> Result<String, fmt::Error> {
        let mut text = String::new();
        prometheus_client::encoding::text::encode(&mut text, &self.registry)?;
        Ok(text)
    }
}

fn seconds(us: u64) -> f64 {
    us as f64 / 1e6
}

/// The scrape-time series, from the [`LiveState`] callback.
struct LiveCollector {
    live: Arc<OnceLock<LiveState>>,
}

impl fmt::Debug for LiveCollector {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("LiveCollector").finish_non_exhaustive()
    }
}

impl Collector for LiveCollector {
    fn encode(&self, mut encoder: DescriptorEncoder<'_>) -> Result<(), fmt::Error> {
        let Some(live) = self.live.get() else {
            return Ok(());
        };
        let live = live();
        let gauge = |encoder: &mut DescriptorEncoder<'_>, name, help, value: usize| {
            let value = i64::try_from(value).unwrap_or(i64::MAX);
            let metric = encoder.encode_descriptor(name, help, None, MetricType::Gauge)?;
            ConstGauge::new(value).encode(metric)
        };
        gauge(
            &mut encoder,
            "queue_depth",
            "Requests waiting for a worker now",
            live.queue_depth,
        )?;
        gauge(
            &mut encoder,
            "queue_capacity",
            "Requests that may wait; past it requests are answered overloaded",
            live.queue_capacity,
        )?;
        let mut info = encoder.encode_descriptor(
            "model_info",
            "Models loaded now (value 1), with their version and architecture",
            None,
            MetricType::Gauge,
        )?;
        for m in &live.models {
            let labels = ModelInfoLabels {
                model: m.name.clone(),
                version: m.version.clone(),
                architecture: m.architecture.clone(),
            };
            ConstGauge::new(1i64).encode(info.encode_family(&labels)?)?;
        }
        let mut state = encoder.encode_descriptor(
            "health_state",
            "The replica's health: 1 for the current state (ok, degraded, draining), 0 for the others",
            None,
            MetricType::Gauge,
        )?;
        for (s, name) in [
            (HealthStatus::Ok, "ok"),
            (HealthStatus::Degraded, "degraded"),
            (HealthStatus::Draining, "draining"),
        ] {
            let value = i64::from(live.status == s);
            ConstGauge::new(value).encode(state.encode_family(&StateLabels { state: name })?)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn live() -> Live {
        Live {
            queue_depth: 3,
            queue_capacity: 8,
            status: HealthStatus::Degraded,
            models: vec![ModelInfo {
                name: "cv".into(),
                version: "1".into(),
                architecture: "cv".into(),
            }],
        }
    }

    #[test]
    fn recorded_values_and_live_state_show_in_the_text() -> Result<(), fmt::Error> {
        let m = Metrics::new();
        m.record_outcome("cv", None);
        m.record_outcome("cv", None);
        m.record_outcome("", Some(ErrorCode::Overloaded));
        m.record_request("cv", 1500, 200);
        m.record_batch("cv", 3, 900);
        m.record_reload(ReloadResult::Error);
        m.set_live(Arc::new(live));
        let text = m.render()?;
        for line in [
            "neurosym_requests_total{model=\"cv\",code=\"ok\"} 2",
            "neurosym_requests_total{model=\"\",code=\"overloaded\"} 1",
            "neurosym_request_duration_seconds_count{model=\"cv\"} 1",
            "neurosym_queue_wait_seconds_sum{model=\"cv\"} 0.0002",
            "neurosym_forward_seconds_count{model=\"cv\"} 1",
            "neurosym_batch_size_sum{model=\"cv\"} 3.0",
            "neurosym_model_reload_total{result=\"error\"} 1",
            "neurosym_queue_depth 3",
            "neurosym_queue_capacity 8",
            "neurosym_model_info{model=\"cv\",version=\"1\",architecture=\"cv\"} 1",
            "neurosym_health_state{state=\"degraded\"} 1",
            "neurosym_health_state{state=\"ok\"} 0",
        ] {
            assert!(text.contains(line), "missing {line:?} in\n{text}");
        }
        assert!(text.ends_with("# EOF\n"), "{text}");
        Ok(())
    }
}
