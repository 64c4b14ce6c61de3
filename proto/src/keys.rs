//! Every zenoh key expression of the service, and helpers to build and parse them.
//!
//! No other crate writes a `neurosym/...` string by hand: they call these.

/// Root of every key of protocol version 1.
pub const PREFIX: &str = "neurosym/v1";

/// Model name that every server answers with its default model.
pub const DEFAULT_MODEL: &str = "default";

/// Shared predict keys of all models, for the server's queryable: `neurosym/v1/predict/*`.
pub const PREDICT_ANY: &str = "neurosym/v1/predict/*";

/// The model list queryable (JSON): `neurosym/v1/models`.
pub const MODELS: &str = "neurosym/v1/models";

/// The health queryable (JSON), answered by every replica: `neurosym/v1/health`.
pub const HEALTH: &str = "neurosym/v1/health";

/// Stats keys of all replicas, for a client's get: `neurosym/v1/stats/*`.
pub const STATS_ANY: &str = "neurosym/v1/stats/*";

/// Liveliness tokens of all replicas, for a client's liveliness get or subscriber:
/// `neurosym/v1/alive/*`.
pub const ALIVE_ANY: &str = "neurosym/v1/alive/*";

/// The QTC labeller queryable: `neurosym/v1/qtc` (options as selector parameters, see
/// [`QtcParams`](crate::QtcParams)).
pub const QTC: &str = "neurosym/v1/qtc";

/// Observation keys of all streams, for the server's subscriber: `neurosym/v1/observe/*`.
pub const OBSERVE_ANY: &str = "neurosym/v1/observe/*";

/// Forecast keys of all streams, for a client's subscriber: `neurosym/v1/forecast/*`.
pub const FORECAST_ANY: &str = "neurosym/v1/forecast/*";

const OBSERVE_PREFIX: &str = "neurosym/v1/observe/";
const FORECAST_PREFIX: &str = "neurosym/v1/forecast/";
const STREAM_ERROR_SUFFIX: &str = "/error";
const PREDICT_PREFIX: &str = "neurosym/v1/predict/";
const REPLICA_PREFIX: &str = "neurosym/v1/replica/";
const STATS_PREFIX: &str = "neurosym/v1/stats/";
const ALIVE_PREFIX: &str = "neurosym/v1/alive/";

/// The shared predict key of a model: `neurosym/v1/predict/<model>`.
///
/// The caller checks the name with [`valid_model_name`] first; an invalid one gives an
/// invalid or wildcard key.
pub fn predict(model: &str) -> String {
    format!("{PREDICT_PREFIX}{model}")
}

/// The predict key of a model on one replica: `neurosym/v1/replica/<zid>/predict/<model>`.
pub fn replica_predict(zid: &str, model: &str) -> String {
    format!("{REPLICA_PREFIX}{zid}/predict/{model}")
}

/// All predict keys of one replica, for its queryable:
/// `neurosym/v1/replica/<zid>/predict/*`.
pub fn replica_predict_any(zid: &str) -> String {
    replica_predict(zid, "*")
}

/// The stats key of one replica: `neurosym/v1/stats/<zid>`.
pub fn stats(zid: &str) -> String {
    format!("{STATS_PREFIX}{zid}")
}

/// The liveliness token of one replica: `neurosym/v1/alive/<zid>`.
pub fn alive(zid: &str) -> String {
    format!("{ALIVE_PREFIX}{zid}")
}

/// Where a planner publishes the frames of stream `stream`: `neurosym/v1/observe/<stream>`.
///
/// The caller checks the name with [`valid_stream_name`] first.
pub fn observe(stream: &str) -> String {
    format!("{OBSERVE_PREFIX}{stream}")
}

/// Where the server publishes the forecasts of stream `stream`: `neurosym/v1/forecast/<stream>`.
pub fn forecast(stream: &str) -> String {
    format!("{FORECAST_PREFIX}{stream}")
}

/// Where the server publishes the errors of stream `stream` (an `ErrorReply` per refused
/// frame or failed forecast): `neurosym/v1/forecast/<stream>/error`. A subscriber on
/// `neurosym/v1/forecast/<stream>/**` gets both.
pub fn stream_error(stream: &str) -> String {
    format!("{FORECAST_PREFIX}{stream}{STREAM_ERROR_SUFFIX}")
}

/// The stream named by an observation key (`neurosym/v1/observe/<stream>`), if it is a plain
/// name.
pub fn stream_from_observe_key(key: &str) -> Option<&str> {
    let stream = key.strip_prefix(OBSERVE_PREFIX)?;
    valid_stream_name(stream).then_some(stream)
}

/// Whether `name` can be a stream name: one key chunk, as a model name.
pub fn valid_stream_name(name: &str) -> bool {
    valid_chunk(name)
}

/// The model named by a predict key, shared (`neurosym/v1/predict/<model>`) or per replica
/// (`neurosym/v1/replica/<zid>/predict/<model>`).
///
/// `None` when the key is neither, or when the model or zid chunk is not a plain name (a
/// wildcard query such as `neurosym/v1/predict/*` names no model).
pub fn model_from_predict_key(key: &str) -> Option<&str> {
    let model = if let Some(model) = key.strip_prefix(PREDICT_PREFIX) {
        model
    } else {
        let rest = key.strip_prefix(REPLICA_PREFIX)?;
        let (zid, model) = rest.split_once("/predict/")?;
        if !valid_chunk(zid) {
            return None;
        }
        model
    };
    valid_model_name(model).then_some(model)
}

/// The zid of a per-replica predict key (`neurosym/v1/replica/<zid>/predict/<model>`).
pub fn zid_from_replica_key(key: &str) -> Option<&str> {
    let rest = key.strip_prefix(REPLICA_PREFIX)?;
    let (zid, model) = rest.split_once("/predict/")?;
    (valid_chunk(zid) && valid_model_name(model)).then_some(zid)
}

/// The zid of a liveliness token key (`neurosym/v1/alive/<zid>`).
pub fn zid_from_alive_key(key: &str) -> Option<&str> {
    let zid = key.strip_prefix(ALIVE_PREFIX)?;
    valid_chunk(zid).then_some(zid)
}

/// The zid of a stats key (`neurosym/v1/stats/<zid>`).
pub fn zid_from_stats_key(key: &str) -> Option<&str> {
    let zid = key.strip_prefix(STATS_PREFIX)?;
    valid_chunk(zid).then_some(zid)
}

/// Whether `name` can be a model name: one non-empty key chunk without key-expression
/// special characters (`/`, `*`, `$`, `?`, `#`).
pub fn valid_model_name(name: &str) -> bool {
    valid_chunk(name)
}

/// One non-empty key-expression chunk that is not a wildcard and has no special character.
fn valid_chunk(chunk: &str) -> bool {
    !chunk.is_empty() && !chunk.contains(['/', '*', '$', '?', '#'])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn built_keys_start_with_prefix() {
        for key in [
            predict("m"),
            replica_predict("z", "m"),
            stats("z"),
            alive("z"),
            PREDICT_ANY.to_string(),
            MODELS.to_string(),
            HEALTH.to_string(),
            STATS_ANY.to_string(),
            ALIVE_ANY.to_string(),
            QTC.to_string(),
            OBSERVE_ANY.to_string(),
            FORECAST_ANY.to_string(),
            observe("s"),
            forecast("s"),
            stream_error("s"),
        ] {
            assert!(key.starts_with(PREFIX), "{key}");
        }
        assert_eq!(replica_predict_any("z"), "neurosym/v1/replica/z/predict/*");
    }

    #[test]
    fn stream_keys_round_trip() {
        assert_eq!(
            stream_from_observe_key(&observe("robot-1")),
            Some("robot-1")
        );
        assert_eq!(stream_from_observe_key(OBSERVE_ANY), None);
        assert_eq!(stream_from_observe_key("neurosym/v1/observe/a/b"), None);
        assert_eq!(stream_error("s"), "neurosym/v1/forecast/s/error");
    }
}
