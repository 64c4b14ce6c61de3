//! Logging: the `--log-format` of the server binary and its `tracing` subscriber.
//!
//! Logs go to stderr, filtered by `RUST_LOG` (default [`DEFAULT_FILTER`]). `text` is
//! `tracing-subscriber`'s human format, with ANSI colours only when stderr is a terminal (so
//! `journalctl` and container logs get none); `json` writes one JSON object per line, the
//! event's fields at the top level next to `timestamp`, `level` and `target` (field list:
//! docs/operations.md, "Logs").

use std::io::IsTerminal;

use tracing::Subscriber;
use tracing_subscriber::EnvFilter;
use tracing_subscriber::fmt::MakeWriter;

/// The filter used when `RUST_LOG` is not set.
pub const DEFAULT_FILTER: &str = "info,zenoh=warn";

/// How log lines are written.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum LogFormat {
    /// Human-readable lines; coloured only on a terminal.
    #[default]
    Text,
    /// One JSON object per line (for containers and log shippers).
    Json,
}

/// A subscriber writing `format` lines through `writer`, filtered by `filter`; `ansi` turns
/// colours on in the text format (never in JSON).
pub fn subscriber<W>(
    format: LogFormat,
    filter: EnvFilter,
    ansi: bool,
    writer: W,
) -> Box<dyn Subscriber + Send + Sync>
where
    W: for<'a> MakeWriter<'a> + Send + Sync + 'static,
{
    let builder = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(writer);
    match format {
        LogFormat::Text => Box::new(builder.with_ansi(ansi).finish()),
        LogFormat::Json => Box::new(
            builder
                .json()
                .flatten_event(true)
                .with_current_span(false)
                .with_span_list(false)
                .finish(),
        ),
    }
}

/// Installs the process-wide subscriber: `format` on stderr, `RUST_LOG` or
/// [`DEFAULT_FILTER`], colours only when stderr is a terminal. A second call does nothing.
pub fn init_logging(format: LogFormat) {
    let filter =
        EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new(DEFAULT_FILTER));
    let ansi = std::io::stderr().is_terminal();
    let _ =
        tracing::subscriber::set_global_default(subscriber(format, filter, ansi, std::io::stderr));
}

#[cfg(test)]
mod tests {
    use std::sync::{Arc, Mutex};

    use super::*;

    /// A writer into a shared buffer.
    #[derive(Clone, Default)]
    struct Buffer(Arc<Mutex<Vec<u8>>>);

    impl std::io::Write for Buffer {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            self.0
                .lock()
                .map_err(|_| std::io::Error::other("poisoned"))?
                .extend_from_slice(buf);
            Ok(buf.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    impl<'a> MakeWriter<'a> for Buffer {
        type Writer = Buffer;
        fn make_writer(&'a self) -> Self::Writer {
            self.clone()
        }
    }

    fn logged(format: LogFormat, ansi: bool) -> String {
        let buffer = Buffer::default();
        let sub = subscriber(format, EnvFilter::new("info"), ansi, buffer.clone());
        tracing::subscriber::with_default(sub, || {
            tracing::info!(request_id = "r-1", code = "bad_request", "error reply");
            tracing::warn!(model = "cv", "second");
        });
        let bytes = buffer.0.lock().map(|b| b.clone()).unwrap_or_default();
        String::from_utf8(bytes).unwrap_or_default()
    }

    #[test]
    fn json_is_one_object_per_line_with_the_fields_on_top() {
        let out = logged(LogFormat::Json, true);
        let lines: Vec<serde_json::Value> = out
            .lines()
            .map(|l| serde_json::from_str(l).expect("each line is one JSON object"))
            .collect();
        assert_eq!(lines.len(), 2, "{out}");
        assert_eq!(lines[0]["level"], "INFO");
        assert_eq!(lines[0]["message"], "error reply");
        assert_eq!(lines[0]["request_id"], "r-1");
        assert_eq!(lines[0]["code"], "bad_request");
        assert_eq!(lines[1]["model"], "cv");
        assert!(lines[0]["timestamp"].is_string() && lines[0]["target"].is_string());
        assert!(!out.contains('\u{1b}'), "no escapes in JSON: {out:?}");
    }

    #[test]
    fn text_has_colours_only_when_asked() {
        assert!(!logged(LogFormat::Text, false).contains('\u{1b}'));
        assert!(logged(LogFormat::Text, true).contains('\u{1b}'));
        assert!(logged(LogFormat::Text, false).contains("request_id=\"r-1\""));
    }
}
