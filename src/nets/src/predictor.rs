//! The [`Predictor`] trait: the one interface the evaluator and the server call, whatever the model.
//!
//! A [`PreparedScene`] is already resampled to the model's step (see `neurosym_core::resample`):
//! `obs_len` frames of every agent, time-major, plus the scene's static key objects. A
//! [`Prediction`] holds K sampled futures per agent, sample-major then time-major. Work is batched
//! by the caller: [`Predictor::predict_batch`] receives several scenes (e.g. concurrent queries) and
//! runs them in as few forwards as the model allows; each job's samples come from its own seeded
//! RNG, so a forecast does not depend on what it was batched with.

use neurosym_core::cv::ConstantVelocity;
use neurosym_core::fans::Fan;
use neurosym_core::qtc::QtcConfig;
use neurosym_core::rng::Rng;
use neurosym_core::track::Point;
use serde::{Deserialize, Serialize};

use crate::{Error, Result};

/// The model families NeuroSyM knows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Architecture {
    /// Constant velocity (no weights).
    Cv,
    /// Social GAN generator (SGAN-20VP-20 with pooling, SGAN-20V-20 without).
    Sgan,
    /// NeuroSyM-SGAN: relative positions at every observed step, weighted by QTC alpha.
    NeurosymSgan,
    /// NeuroSyM-SGAN with every neighbour weight set to one constant (the ablation).
    NeurosymSganConst,
    /// DA-RNN (dual-stage attention RNN) predicting the centre agent of each cluster.
    Darnn,
    /// DA-RNN with QTC alpha scaling its input attention.
    NeurosymDarnn,
}

impl Architecture {
    /// The name used on the command line and in manifests.
    pub fn name(self) -> &'static str {
        match self {
            Self::Cv => "cv",
            Self::Sgan => "sgan",
            Self::NeurosymSgan => "neurosym-sgan",
            Self::NeurosymSganConst => "neurosym-sgan-const",
            Self::Darnn => "darnn",
            Self::NeurosymDarnn => "neurosym-darnn",
        }
    }
}

impl std::fmt::Display for Architecture {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Architecture {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        [
            Self::Cv,
            Self::Sgan,
            Self::NeurosymSgan,
            Self::NeurosymSganConst,
            Self::Darnn,
            Self::NeurosymDarnn,
        ]
        .into_iter()
        .find(|a| a.name() == s)
        .ok_or_else(|| Error::Config(format!("unknown architecture {s:?}")))
    }
}

/// What a loaded model is and what it accepts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelSpec {
    /// Model name (the file stem, or `cv`).
    pub name: String,
    /// Version string from the manifest (changes with every trained file).
    pub version: String,
    /// Model family.
    pub architecture: Architecture,
    /// Observed frames the model reads.
    pub obs_len: usize,
    /// Steps the model was trained to predict.
    pub pred_len: usize,
    /// Longest horizon it serves, in steps.
    pub max_horizon: usize,
    /// Seconds per step (0.4 for ETH/UCY and JRDB at 2.5 Hz).
    pub time_step: f64,
    /// The QTC settings whose alpha the model consumes, if any.
    pub qtc: Option<QtcConfig>,
    /// Whether the model reads the scene's static objects.
    pub uses_static_objects: bool,
}

/// A scene resampled to the model's step.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PreparedScene {
    /// Observed frames per agent.
    pub obs_len: usize,
    /// Number of agents P.
    pub num_agents: usize,
    /// Positions, time-major: `t * num_agents + agent`, `obs_len * num_agents` points.
    pub positions: Vec<Point>,
    /// Static key objects (doors, counters), metres.
    pub static_objects: Vec<Point>,
}

impl PreparedScene {
    /// Checks the buffer sizes and that every coordinate is finite.
    pub fn check(&self) -> Result<()> {
        if self.positions.len() != self.obs_len * self.num_agents {
            return Err(Error::Input(format!(
                "scene has {} points, expected obs_len {} x agents {}",
                self.positions.len(),
                self.obs_len,
                self.num_agents
            )));
        }
        if self
            .positions
            .iter()
            .chain(&self.static_objects)
            .flatten()
            .any(|v| !v.is_finite())
        {
            return Err(Error::Input("scene has a non-finite coordinate".into()));
        }
        Ok(())
    }
}

/// Per-job options.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PredictOptions {
    /// Samples K (≥ 1).
    pub samples: usize,
    /// Steps to predict (≥ 1, ≤ the model's `max_horizon`).
    pub horizon: usize,
    /// Seed of this job's RNG.
    pub seed: u64,
}

/// K futures for every agent of a scene.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Prediction {
    /// Samples K.
    pub samples: usize,
    /// Steps per sample.
    pub horizon: usize,
    /// Agents P.
    pub num_agents: usize,
    /// Positions, `(sample * horizon + t) * num_agents + agent`.
    pub positions: Vec<Point>,
}

impl Prediction {
    /// Position of `agent` at step `t` of sample `sample`.
    pub fn at(&self, sample: usize, t: usize, agent: usize) -> Point {
        self.positions[(sample * self.horizon + t) * self.num_agents + agent]
    }
}

/// One scene and its options, as batched by the caller.
#[derive(Debug, Clone, Copy)]
pub struct PredictJob<'a> {
    /// The scene.
    pub scene: &'a PreparedScene,
    /// Its options.
    pub options: PredictOptions,
}

impl<'a> PredictJob<'a> {
    /// One job per scene of `scenes`, in order, scene `i` with the options `options(i)`.
    pub fn for_scenes(
        scenes: &'a [PreparedScene],
        mut options: impl FnMut(usize) -> PredictOptions,
    ) -> Vec<Self> {
        scenes
            .iter()
            .enumerate()
            .map(|(i, scene)| PredictJob {
                scene,
                options: options(i),
            })
            .collect()
    }
}

/// A trajectory predictor. Implementations are immutable after loading and shareable across
/// threads; inference state (buffers) lives on the caller's side or inside the call.
pub trait Predictor: Send + Sync {
    /// What the model is.
    fn spec(&self) -> &ModelSpec;

    /// Predicts every job; one result per job, in order. An empty scene gives an empty prediction.
    fn predict_batch(&self, jobs: &[PredictJob<'_>]) -> Result<Vec<Prediction>>;

    /// [`Predictor::predict_batch`], allowed to use `threads` threads (the caller's and
    /// `threads − 1` more) on a batch large enough to gain from them; the same predictions, bit
    /// for bit. The default ignores `threads`.
    fn predict_batch_wide(
        &self,
        jobs: &[PredictJob<'_>],
        threads: usize,
    ) -> Result<Vec<Prediction>> {
        let _ = threads;
        self.predict_batch(jobs)
    }

    /// Predicts one scene.
    fn predict(&self, scene: &PreparedScene, options: PredictOptions) -> Result<Prediction> {
        let mut out = self.predict_batch(&[PredictJob { scene, options }])?;
        out.pop()
            .ok_or_else(|| Error::Input("predictor returned no result".into()))
    }
}

/// Checks a job against a spec (obs_len, horizon, samples, finite input).
pub fn check_job(spec: &ModelSpec, job: &PredictJob<'_>) -> Result<()> {
    job.scene.check()?;
    if job.scene.obs_len != spec.obs_len {
        return Err(Error::Input(format!(
            "scene has {} observed frames, model {} reads {}",
            job.scene.obs_len, spec.name, spec.obs_len
        )));
    }
    let o = job.options;
    if o.samples == 0 || o.horizon == 0 || o.horizon > spec.max_horizon {
        return Err(Error::Input(format!(
            "samples {} / horizon {} out of range (samples >= 1, 1 <= horizon <= {})",
            o.samples, o.horizon, spec.max_horizon
        )));
    }
    Ok(())
}

/// Checks every job of a batch against a spec ([`check_job`]); the first misfit is the error.
pub fn check_jobs(spec: &ModelSpec, jobs: &[PredictJob<'_>]) -> Result<()> {
    jobs.iter().try_for_each(|job| check_job(spec, job))
}

/// Constant velocity as a [`Predictor`]: the `cv` model (the server's fallback, sampled as CV-S)
/// and the hand-made fans `fan` and `speed-fan` ([`Fan`]).
#[derive(Debug, Clone)]
pub struct CvPredictor {
    spec: ModelSpec,
    sampler: CvSampler,
}

/// How a [`CvPredictor`] draws its samples.
#[derive(Debug, Clone, Copy, PartialEq)]
enum CvSampler {
    /// CV-S: random rotations and speed factors.
    Spread(ConstantVelocity),
    /// A hand-made fan.
    Fan(Fan),
}

impl CvPredictor {
    /// `cv` at the given step and observation length, serving horizons up to `max_horizon`.
    pub fn new(time_step: f64, obs_len: usize, max_horizon: usize) -> Self {
        Self {
            spec: ModelSpec {
                name: "cv".into(),
                version: "1".into(),
                architecture: Architecture::Cv,
                obs_len,
                pred_len: max_horizon,
                max_horizon,
                time_step,
                qtc: None,
                uses_static_objects: false,
            },
            sampler: CvSampler::Spread(ConstantVelocity::default()),
        }
    }

    /// The same predictor with the sample spread of `model` (used when K > 1).
    pub fn with_model(mut self, model: ConstantVelocity) -> Self {
        self.sampler = CvSampler::Spread(model);
        self
    }

    /// The same predictor drawing `fan`'s samples, named after it (`fan`, `speed-fan`).
    pub fn with_fan(mut self, fan: Fan) -> Self {
        self.sampler = CvSampler::Fan(fan);
        self.spec.name = fan.name().into();
        self
    }
}

impl Predictor for CvPredictor {
    fn spec(&self) -> &ModelSpec {
        &self.spec
    }

    fn predict_batch(&self, jobs: &[PredictJob<'_>]) -> Result<Vec<Prediction>> {
        jobs.iter()
            .map(|job| {
                check_job(&self.spec, job)?;
                let (s, o) = (job.scene, job.options);
                let mut rng = Rng::new(o.seed);
                let (obs, p) = (&s.positions, s.num_agents);
                let positions = match self.sampler {
                    CvSampler::Spread(cv) => {
                        cv.predict(obs, s.obs_len, p, o.horizon, o.samples, &mut rng)
                    }
                    CvSampler::Fan(fan) => {
                        fan.predict(obs, s.obs_len, p, o.horizon, o.samples, &mut rng)
                    }
                };
                Ok(Prediction {
                    samples: o.samples,
                    horizon: o.horizon,
                    num_agents: s.num_agents,
                    positions,
                })
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene() -> PreparedScene {
        PreparedScene {
            obs_len: 2,
            num_agents: 2,
            positions: vec![[0.0, 0.0], [5.0, 5.0], [1.0, 0.0], [5.0, 4.0]],
            static_objects: vec![],
        }
    }

    #[test]
    fn cv_predictor_repeats_the_last_step() -> Result<()> {
        let cv = CvPredictor::new(0.4, 2, 12);
        let p = cv.predict(
            &scene(),
            PredictOptions {
                samples: 1,
                horizon: 2,
                seed: 0,
            },
        )?;
        assert_eq!(p.at(0, 1, 0), [3.0, 0.0]);
        assert_eq!(p.at(0, 0, 1), [5.0, 3.0]);
        Ok(())
    }

    #[test]
    fn jobs_are_checked() {
        let cv = CvPredictor::new(0.4, 2, 12);
        let bad = PredictOptions {
            samples: 1,
            horizon: 13,
            seed: 0,
        };
        assert!(cv.predict(&scene(), bad).is_err());
        let mut s = scene();
        s.positions[1][0] = f64::NAN;
        assert!(
            cv.predict(
                &s,
                PredictOptions {
                    samples: 1,
                    horizon: 2,
                    seed: 0
                }
            )
            .is_err()
        );
        let empty = PreparedScene {
            obs_len: 2,
            ..PreparedScene::default()
        };
        let p = cv
            .predict(
                &empty,
                PredictOptions {
                    samples: 3,
                    horizon: 2,
                    seed: 0,
                },
            )
            .expect("empty scene");
        assert!(p.positions.is_empty());
    }

    #[test]
    fn architecture_names_round_trip() {
        for a in [
            Architecture::Cv,
            Architecture::NeurosymSganConst,
            Architecture::NeurosymDarnn,
        ] {
            assert_eq!(a.name().parse::<Architecture>().ok(), Some(a));
        }
    }
}
