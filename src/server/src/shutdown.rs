//! Shutdown plumbing (mini-redis style): [`shutdown_signal`] for `main`, and [`Shutdown`], the
//! listener that background tasks `select!` on.
//!
//! `run` owns a `broadcast::Sender<()>`; dropping it wakes every [`Shutdown`]. Each task also
//! holds a clone of an `mpsc::Sender<()>`, so `run` knows all tasks are gone when `recv()` on the
//! other end returns `None`.

use tokio::sync::broadcast;
use tracing::info;

/// Completes on SIGINT (ctrl-c) or, on Unix, SIGTERM.
pub async fn shutdown_signal() {
    let ctrl_c = async {
        if let Err(e) = tokio::signal::ctrl_c().await {
            tracing::error!(cause = %e, "cannot listen for ctrl-c");
            std::future::pending::<()>().await;
        }
    };
    #[cfg(unix)]
    let terminate = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut signal) => {
                signal.recv().await;
            }
            Err(e) => {
                tracing::error!(cause = %e, "cannot listen for SIGTERM");
                std::future::pending::<()>().await;
            }
        }
    };
    #[cfg(not(unix))]
    let terminate = std::future::pending::<()>();
    tokio::select! {
        _ = ctrl_c => info!("SIGINT received"),
        _ = terminate => info!("SIGTERM received"),
    }
}

/// Listens for the server's shutdown notice.
#[derive(Debug)]
pub struct Shutdown {
    is_shutdown: bool,
    notify: broadcast::Receiver<()>,
}

impl Shutdown {
    /// A listener on `notify`.
    pub fn new(notify: broadcast::Receiver<()>) -> Self {
        Self {
            is_shutdown: false,
            notify,
        }
    }

    /// Waits for the notice (returns at once if it was already received).
    pub async fn recv(&mut self) {
        if self.is_shutdown {
            return;
        }
        // Closed (sender dropped) or a value: either way, shut down.
        let _ = self.notify.recv().await;
        self.is_shutdown = true;
    }
}
