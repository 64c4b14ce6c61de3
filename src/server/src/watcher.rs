//! `Watcher`: polls the models folder and keeps the registry in step with it (hot reload).
//!
//! Each poll lists `*.safetensors` files (`*.tmp` files, which writers rename into place, and
//! anything else are ignored) and compares each file's fingerprint (length, modification
//! time and inode) with the last poll. A new or changed file is read, validated and warmed up by
//! `neurosym_nets::loader` on a blocking thread, then swapped in; a file that fails keeps the
//! previous model of its name serving, is reported in `models.rejected`, and is retried when it
//! changes again. A deleted file unloads its model (`cv` is built in and stays; `default` falls
//! back to `cv`).

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::SystemTime;

use neurosym_nets::fast::InferenceBackend;
use neurosym_nets::loader::predictor_from_bytes_with;
use neurosym_nets::model_file::{MANIFEST_KEY, read_metadata};
use tracing::{debug, info, warn};

use crate::registry::{ModelRegistry, ServedModel};
use crate::reload_result::ReloadResult;
use crate::shutdown::Shutdown;
use crate::stats::ServerStats;

/// Extension of model files.
const MODEL_EXTENSION: &str = "safetensors";

/// What identifies one version of a file without reading it. The inode catches a file renamed
/// into place on file systems whose modification times are coarse.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Fingerprint {
    len: u64,
    modified: Option<SystemTime>,
    inode: u64,
}

impl Fingerprint {
    fn of(meta: &std::fs::Metadata) -> Self {
        #[cfg(unix)]
        let inode = std::os::unix::fs::MetadataExt::ino(meta);
        #[cfg(not(unix))]
        let inode = 0;
        Self {
            len: meta.len(),
            modified: meta.modified().ok(),
            inode,
        }
    }
}

/// What the last look at a file found.
#[derive(Debug, Clone)]
struct Seen {
    fingerprint: Fingerprint,
    /// The model name it serves under, if it loaded.
    serving: Option<String>,
}

/// What one poll changed.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct PollReport {
    /// Models loaded (new or changed files).
    pub loaded: Vec<String>,
    /// Files rejected.
    pub rejected: Vec<PathBuf>,
    /// Models unloaded (deleted files).
    pub unloaded: Vec<String>,
}

/// The models-folder poller. See the module docs.
#[derive(Debug)]
pub struct Watcher {
    dir: PathBuf,
    backend: InferenceBackend,
    registry: Arc<ModelRegistry>,
    stats: Arc<ServerStats>,
    seen: HashMap<PathBuf, Seen>,
    dir_missing_logged: bool,
}

impl Watcher {
    /// A watcher of `dir` feeding `registry`, loading the SGAN family on `backend`.
    pub fn new(
        dir: PathBuf,
        backend: InferenceBackend,
        registry: Arc<ModelRegistry>,
        stats: Arc<ServerStats>,
    ) -> Self {
        Self {
            dir,
            backend,
            registry,
            stats,
            seen: HashMap::new(),
            dir_missing_logged: false,
        }
    }

    /// Polls every `interval` until `shutdown` fires. Each poll runs on a blocking thread.
    pub async fn run(mut self, interval: std::time::Duration, mut shutdown: Shutdown) {
        let mut ticker = tokio::time::interval(interval);
        ticker.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
        ticker.tick().await; // the first tick is immediate; the caller polled once already
        loop {
            tokio::select! {
                _ = ticker.tick() => {}
                _ = shutdown.recv() => return,
            }
            self = match tokio::task::spawn_blocking(move || {
                self.poll();
                self
            })
            .await
            {
                Ok(watcher) => watcher,
                Err(e) => {
                    warn!(cause = %e, "model watcher poll panicked; hot reload stops");
                    return;
                }
            };
        }
    }

    /// One scan of the folder (blocking: reads and validates changed files).
    pub fn poll(&mut self) -> PollReport {
        let mut report = PollReport::default();
        let files = match self.list() {
            Ok(files) => {
                self.dir_missing_logged = false;
                files
            }
            Err(e) => {
                if !self.dir_missing_logged {
                    warn!(dir = %self.dir.display(), cause = %e, "cannot list the models folder; serving built-in models only, will retry");
                    self.dir_missing_logged = true;
                }
                Vec::new()
            }
        };
        let mut present = Vec::with_capacity(files.len());
        for (path, fingerprint) in files {
            present.push(path.clone());
            if self
                .seen
                .get(&path)
                .is_some_and(|s| s.fingerprint == fingerprint)
            {
                continue;
            }
            let previous = self.seen.get(&path).and_then(|s| s.serving.clone());
            let serving = match self.load(&path) {
                Ok(model) => {
                    let name = model.name().to_string();
                    let spec = model.predictor.spec();
                    info!(file = %path.display(), model = %name, version = %spec.version, architecture = %spec.architecture, "model loaded");
                    self.registry.insert(model);
                    self.stats.record_reload(ReloadResult::Ok);
                    report.loaded.push(name.clone());
                    Some(name)
                }
                Err(reason) => {
                    warn!(file = %path.display(), cause = %reason, kept = previous.as_deref().unwrap_or("none"), "model file rejected");
                    self.registry.reject(&path, &reason);
                    self.stats.record_reload(ReloadResult::Error);
                    report.rejected.push(path.clone());
                    previous
                }
            };
            self.seen.insert(
                path,
                Seen {
                    fingerprint,
                    serving,
                },
            );
        }
        let gone: Vec<PathBuf> = self
            .seen
            .keys()
            .filter(|p| !present.contains(p))
            .cloned()
            .collect();
        for path in gone {
            let Some(seen) = self.seen.remove(&path) else {
                continue;
            };
            self.registry.clear_rejection(&path);
            if let Some(name) = seen.serving {
                info!(file = %path.display(), model = %name, "model file deleted; model unloaded");
                self.registry.remove(&name);
                self.stats.record_reload(ReloadResult::Unloaded);
                report.unloaded.push(name);
            }
        }
        if report != PollReport::default() {
            debug!(?report, "models folder changed");
        }
        report
    }

    /// Model files in the folder with their fingerprints.
    fn list(&self) -> std::io::Result<Vec<(PathBuf, Fingerprint)>> {
        let mut files = Vec::new();
        for entry in std::fs::read_dir(&self.dir)? {
            let Ok(entry) = entry else { continue };
            let path = entry.path();
            if path.extension().and_then(|e| e.to_str()) != Some(MODEL_EXTENSION) {
                continue;
            }
            // A file deleted between the listing and here is simply not present.
            let Ok(meta) = std::fs::metadata(&path) else {
                continue;
            };
            if !meta.is_file() {
                continue;
            }
            files.push((path, Fingerprint::of(&meta)));
        }
        files.sort_by(|a, b| a.0.cmp(&b.0));
        Ok(files)
    }

    /// Reads, validates and warms up one file.
    fn load(&self, path: &Path) -> Result<ServedModel, String> {
        let name = path
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or_default();
        if let Some(reason) = self.registry.reserved_name_reason(name) {
            return Err(reason);
        }
        let bytes = std::fs::read(path).map_err(|e| format!("cannot read the file: {e}"))?;
        let predictor =
            predictor_from_bytes_with(name, &bytes, self.backend).map_err(|e| e.to_string())?;
        ServedModel::new(predictor, Some(path.to_path_buf()), manifest_json(&bytes))
            .map_err(|e| format!("invalid QTC settings: {e}"))
    }
}

/// The file's manifest as JSON; for released SGAN checkpoints, their metadata (JSON values
/// parsed where they are JSON).
fn manifest_json(bytes: &[u8]) -> serde_json::Value {
    let Ok(meta) = read_metadata(bytes) else {
        return serde_json::Value::Null;
    };
    let parse = |s: &String| {
        serde_json::from_str(s).unwrap_or_else(|_| serde_json::Value::String(s.clone()))
    };
    match meta.get(MANIFEST_KEY) {
        Some(manifest) => parse(manifest),
        None => {
            serde_json::Value::Object(meta.iter().map(|(k, v)| (k.clone(), parse(v))).collect())
        }
    }
}
