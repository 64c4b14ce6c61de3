//! The forecast options every forecasting subcommand takes (`predict`, `stream`): samples,
//! horizon, seed, and the per-person modes, as one `clap` group.

use clap::Args;
use neurosym_proto::{Horizon, PredictOptions};

/// Forecast option flags; each, when given, overrides the request's own option.
#[derive(Debug, Clone, Default, Args)]
pub struct ForecastFlags {
    /// Samples K per agent (joint draws of the scene).
    #[arg(long)]
    pub samples: Option<u32>,
    /// Horizon in model steps.
    #[arg(long)]
    pub horizon: Option<u32>,
    /// Sampler seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Per-person modes K: up to K paths per agent with a confidence each.
    #[arg(long)]
    pub modes: Option<u32>,
    /// Joint draws M the modes are reduced from (default: the server's).
    #[arg(long)]
    pub draws: Option<u32>,
}

impl ForecastFlags {
    /// Writes the given flags into `options`.
    pub fn apply(&self, options: &mut PredictOptions) {
        if let Some(k) = self.samples {
            options.samples = Some(k);
        }
        if let Some(h) = self.horizon {
            options.horizon = Some(Horizon::Steps(h));
        }
        if let Some(seed) = self.seed {
            options.seed = Some(seed);
        }
        if let Some(k) = self.modes {
            options.modes = Some(k);
        }
        if let Some(m) = self.draws {
            options.draws = Some(m);
        }
    }

    /// The options of the flags alone.
    pub fn options(&self) -> PredictOptions {
        let mut options = PredictOptions::default();
        self.apply(&mut options);
        options
    }
}
