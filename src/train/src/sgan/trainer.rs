//! [`SganTrainer`]: the SGAN family (SGAN, NeuroSyM-SGAN, the constant-alpha ablation) as a
//! [`Trainable`]: one iteration is one discriminator step then one generator step, each on a fresh
//! batch of `--batch-size` scenes; validation with one sample (Social GAN's `check_accuracy`); the
//! model file holds the generator's last state.

use std::collections::{BTreeMap, HashMap};
use std::io::Write;

use anyhow::{Result, ensure};
use candle_core::{Device, Tensor};
use neurosym_core::dataset::EthUcyScene;
use neurosym_core::metrics::Protocol;
use neurosym_core::rng::Rng;
use neurosym_core::window::WindowConfig;
use neurosym_nets::loader::predictor_from_bytes;
use neurosym_nets::model_file::{FORMAT_VERSION, Manifest, TrainingInfo};
use neurosym_nets::predictor::Architecture;
use neurosym_nets::sgan::SganConfig;
use serde::{Deserialize, Serialize};

use super::args::SganArgs;
use super::data::SganData;
use super::models::Models;
use super::step::{CandleGeneratorStep, GeneratorRecipe, GeneratorStep, discriminator_step};
use super::validation::{ValRecord, validate_one_sample};
use crate::batch::{Batch, Loader, Sample, collate};
use crate::evaluate::evaluate_windows;
use crate::learner::{FinishedRun, Trainable, source_revision};

/// The losses of one iteration.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StepLosses {
    /// Discriminator loss (0 when the D step is skipped).
    pub d: f64,
    /// Generator variety loss × `l2_weight`.
    pub g_l2: f64,
    /// Generator adversarial loss.
    pub g_adv: f64,
}

/// The SGAN family's checkpoint metadata beside the loop's.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SganMeta {
    /// G's Adam steps.
    opt_g_steps: u64,
    /// D's Adam steps.
    opt_d_steps: u64,
    /// The ablation's constant neighbour weight (informative).
    alpha_constant: Option<f32>,
}

/// An SGAN-family run: its arguments, data, models and generator step.
pub struct SganTrainer {
    args: SganArgs,
    arch: Architecture,
    cfg: SganConfig,
    data: SganData,
    iterations: u64,
    models: Models,
    /// Whether each iteration starts with a D step (the recipe's; a run without one never
    /// touches D's weights and draws nothing for it).
    train_discriminator: bool,
    /// How the G step is computed (candle autograd, the reference).
    generator_step: Box<dyn GeneratorStep>,
}

impl SganTrainer {
    /// Loads the data of `args` and builds the models with SGAN's init drawn from `rng` (the run's
    /// RNG, which then goes on to the training loop).
    pub fn new(args: &SganArgs, rng: &mut Rng) -> Result<Self> {
        let (arch, alpha_mode) = args.arch.architecture();
        ensure!(
            args.batch_size > 0 && args.best_k > 0,
            "--batch-size and --best-k must be positive"
        );
        let qtc = args.qtc.config()?;
        let mut cfg = match arch {
            Architecture::Sgan => SganConfig::sgan_20vp_20(),
            _ => SganConfig::neurosym(),
        };
        cfg.pred_len = args.pred_len;
        let data = SganData::load(args, &cfg, qtc, alpha_mode)?;
        // Social GAN: int(num_epochs * len(train scenes) / batch_size / d_steps), d_steps = 1.
        let iterations = args.run.iterations.unwrap_or_else(|| {
            (args.epochs * data.train.len() as f64 / args.batch_size as f64) as u64
        });
        ensure!(iterations > 0, "zero iterations");
        let models = Models::new(&cfg, args.g_lr, args.d_lr, rng)?;
        let generator_step = Box::new(CandleGeneratorStep {
            cfg: cfg.clone(),
            recipe: GeneratorRecipe {
                best_k: args.best_k,
                l2_weight: args.l2_weight,
                clip_g: args.clip_g,
            },
        });
        Ok(Self {
            args: args.clone(),
            arch,
            cfg,
            data,
            iterations,
            models,
            train_discriminator: true,
            generator_step,
        })
    }

    /// The next batch of training scenes from `loader`, as tensors.
    fn next_batch(&self, loader: &mut Loader, rng: &mut Rng) -> Result<Batch> {
        let idx = loader.next_batch(rng);
        let batch: Vec<&Sample> = idx.iter().map(|&i| &self.data.train[i]).collect();
        collate(&batch, self.cfg.obs_len, self.cfg.pred_len, &Device::Cpu)
    }

    /// The manifest's training recipe, with the validation history.
    fn recipe(&self, history: &[ValRecord]) -> Result<BTreeMap<String, serde_json::Value>> {
        let a = &self.args;
        let mut recipe = BTreeMap::new();
        for (k, v) in [
            ("g_lr", serde_json::json!(a.g_lr)),
            ("d_lr", serde_json::json!(a.d_lr)),
            ("clip_g", serde_json::json!(a.clip_g)),
            ("best_k", serde_json::json!(a.best_k)),
            ("l2_weight", serde_json::json!(a.l2_weight)),
            ("d_type", serde_json::json!("global")),
            ("d_steps", serde_json::json!(1)),
            ("g_steps", serde_json::json!(1)),
            ("final_state", serde_json::json!("last (as SGAN's g_state)")),
            ("val_history", serde_json::to_value(history)?),
        ] {
            recipe.insert(k.to_string(), v);
        }
        Ok(recipe)
    }

    /// The manifest's description of the training data.
    fn data_description(&self) -> String {
        if self.args.dataset == "all" {
            "eth_ucy: union of the five train splits; validated on the union of the val splits"
                .into()
        } else {
            format!(
                "eth_ucy/{} leave-one-out: train on the other four scenes' train splits",
                self.args.dataset
            )
        }
    }
}

impl Trainable for SganTrainer {
    const CHECKPOINT_KEY: &'static str = "neurosym.checkpoint";
    type Losses = StepLosses;
    type Record = ValRecord;
    type Meta = SganMeta;

    fn run_args(&self) -> Result<serde_json::Value> {
        Ok(serde_json::to_value(&self.args)?)
    }

    fn iterations(&self) -> u64 {
        self.iterations
    }

    fn loader(&self) -> Loader {
        Loader::new(self.data.train.len(), self.args.batch_size)
    }

    fn describe(&self) -> String {
        format!(
            "{} windows train, {} val, {} test; {} iterations",
            self.data.train.len(),
            self.data.val.len(),
            self.data.test_windows.len(),
            self.iterations
        )
    }

    fn step(&mut self, iteration: u64, loader: &mut Loader, rng: &mut Rng) -> Result<StepLosses> {
        let mut losses = StepLosses::default();
        if self.train_discriminator {
            let b = self.next_batch(loader, rng)?;
            losses.d = discriminator_step(&mut self.models, &b, &self.cfg, rng)?;
        }
        let b = self.next_batch(loader, rng)?;
        let g = self.generator_step.step(&mut self.models, &b, rng)?;
        (losses.g_l2, losses.g_adv) = (g.l2, g.adv);
        ensure!(
            losses.d.is_finite() && losses.g_l2.is_finite() && losses.g_adv.is_finite(),
            "loss diverged at iteration {}",
            iteration + 1
        );
        Ok(losses)
    }

    fn validate(&mut self, iteration: u64, _epoch: u64, last: &StepLosses) -> Result<ValRecord> {
        self.generator_step.sync(&mut self.models)?;
        // Own RNG stream per validation, so validation never shifts the training stream.
        let mut vrng = Rng::with_stream(self.args.run.seed, 1_000_000 + iteration);
        let val: Vec<&Sample> = self.data.val.iter().collect();
        let (ade, fde) = validate_one_sample(&self.models.g, &val, &self.cfg, &mut vrng)?;
        Ok(ValRecord {
            iteration,
            ade,
            fde,
            d_loss: last.d,
            g_l2: last.g_l2,
            g_adv: last.g_adv,
        })
    }

    fn progress_message(record: &ValRecord) -> String {
        format!("val ADE {:.3} FDE {:.3}", record.ade, record.fde)
    }

    fn state(&mut self) -> Result<(HashMap<String, Tensor>, SganMeta)> {
        self.generator_step.sync(&mut self.models)?;
        let meta = SganMeta {
            opt_g_steps: self.models.opt_g.steps(),
            opt_d_steps: self.models.opt_d.steps(),
            alpha_constant: self.data.qtc.and_then(|s| s.alpha_constant),
        };
        Ok((self.models.checkpoint_tensors()?, meta))
    }

    fn restore(&mut self, tensors: &HashMap<String, Tensor>, meta: &SganMeta) -> Result<()> {
        self.models
            .restore(tensors, meta.opt_g_steps, meta.opt_d_steps)?;
        self.generator_step.reload(&self.models)
    }

    fn model_file(
        &mut self,
        run: &FinishedRun<'_, ValRecord>,
    ) -> Result<(Manifest, HashMap<String, Tensor>)> {
        self.generator_step.sync(&mut self.models)?;
        let manifest = Manifest {
            format_version: FORMAT_VERSION,
            name: run.name.clone(),
            version: format!("{}-s{}", run.created_at as u64, self.args.run.seed),
            architecture: self.arch,
            config: serde_json::to_value(&self.cfg)?,
            time_step: 0.4,
            obs_len: self.cfg.obs_len,
            pred_len: self.cfg.pred_len,
            qtc: self.data.qtc,
            training: Some(TrainingInfo {
                data: self.data_description(),
                train_scenes: self.data.train_scenes.clone(),
                train_windows: self.data.train.len(),
                seed: self.args.run.seed,
                iterations: run.iterations,
                batch_size: self.args.batch_size,
                seconds: run.seconds,
                recipe: self.recipe(run.history)?,
            }),
            metrics: BTreeMap::new(),
            created_at: run.created_at,
            source_revision: source_revision(),
        };
        Ok((manifest, self.models.generator_tensors()?))
    }

    /// Best of `--eval-samples`, scene protocol, through the same loader and predictor the server
    /// and `eval` use. The test split is sampled with the stream `neurosym-train eval --dataset
    /// <scene>` uses (one per scene), so `eval --seed <seed>` on the written file reproduces the
    /// manifest's test numbers.
    fn evaluate_final(
        &self,
        bytes: &[u8],
        manifest: &mut Manifest,
        log: &mut dyn Write,
    ) -> Result<()> {
        let predictor = predictor_from_bytes(&manifest.name, bytes)?;
        let wcfg = WindowConfig::sgan(self.args.pred_len);
        let test_stream = self
            .args
            .dataset
            .parse::<EthUcyScene>()
            .map(|scene| scene as u64)
            .unwrap_or(0);
        let (val, test) = (&self.data.val_windows, &self.data.test_windows);
        for (split, windows, stream) in [("val", val, 0), ("test", test, test_stream)] {
            if self.args.run.final_eval.includes(split) && !windows.is_empty() {
                let s = evaluate_windows(
                    predictor.as_ref(),
                    windows,
                    &wcfg,
                    self.args.eval_samples,
                    Protocol::Scene,
                    self.args.run.seed,
                    stream,
                )?;
                writeln!(log, "final {split}: {}", serde_json::to_string(&s)?)?;
                manifest.metrics.insert(split.to_string(), s);
            }
        }
        Ok(())
    }
}
