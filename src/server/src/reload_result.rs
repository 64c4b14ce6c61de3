//! `ReloadResult`: what became of a model-file event, counted by the stats and by Prometheus.

/// The outcome of a model-file load, for `neurosym_model_reload_total{result}`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReloadResult {
    /// A new or changed file was loaded and now serves.
    Ok,
    /// A file was rejected; the previous model of that name (if any) keeps serving.
    Error,
    /// A deleted file's model was unloaded.
    Unloaded,
}
