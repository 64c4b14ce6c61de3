//! How a run shows and measures its progress: the progress bar (iterations per second and ETA),
//! the wall clock that adds up across resumes, and when a periodic action is due.

use std::time::Instant;

/// Whether a periodic action (validation, checkpoint) every `every` iterations is due after
/// `iteration` of `iterations`: on every multiple of `every` and at the last iteration.
pub(crate) fn due(iteration: u64, every: u64, iterations: u64) -> bool {
    iteration.is_multiple_of(every) || iteration == iterations
}

/// The training progress bar at `position` of `iterations` (hidden when `quiet`): elapsed time,
/// iterations per second, ETA and the last validation message.
pub(crate) fn progress_bar(quiet: bool, iterations: u64, position: u64) -> indicatif::ProgressBar {
    let bar = if quiet {
        indicatif::ProgressBar::hidden()
    } else {
        indicatif::ProgressBar::new(iterations)
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{elapsed_precise} [{bar:30}] {pos}/{len} {per_sec} ETA {eta} {msg}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar.set_position(position);
    bar
}

/// Wall time of a run across resumes: the seconds of earlier sessions plus this one's.
pub(crate) struct WallClock {
    started: Instant,
    base_s: f64,
}

impl WallClock {
    /// Starts now, after `base_s` seconds of earlier sessions.
    pub(crate) fn start(base_s: f64) -> Self {
        Self {
            started: Instant::now(),
            base_s,
        }
    }

    /// Seconds in total so far.
    pub(crate) fn seconds(&self) -> f64 {
        self.base_s + self.started.elapsed().as_secs_f64()
    }
}
