//! [`SganTrainer`]: the SGAN family (SGAN, NeuroSyM-SGAN, the constant-alpha ablation) as a
//! [`Trainable`]: one iteration is one discriminator step then one generator step, each on a fresh
//! batch of `--batch-size` scenes; validation with one sample (Social GAN's `check_accuracy`); the
//! model file holds the generator's last state.

use std::collections::{BTreeMap, HashMap};

use anyhow::{Result, ensure};
use candle_core::{Device, Tensor};
use clap::ValueEnum;
use neurosym_core::dataset::EthUcyScene;
use neurosym_core::metrics::Protocol;
use neurosym_core::rng::Rng;
use neurosym_core::window::{SceneWindow, WindowConfig};
use neurosym_nets::loader::predictor_from_bytes;
use neurosym_nets::model_file::{FORMAT_VERSION, Manifest, TrainingInfo};
use neurosym_nets::predictor::Architecture;
use neurosym_nets::sgan::SganConfig;
use serde::{Deserialize, Serialize};

use super::args::{Backend, DiscriminatorArg, KeepArg, SganArgs};
use super::best::BestState;
use super::data::{CAFE_SOURCE, SganData};
use super::fast_step::FastStep;
use super::models::Models;
use super::schedule::cosine_lr;
use super::step::{
    CandleGeneratorStep, GeneratorRecipe, GeneratorStep, Scores, discriminator_step,
};
use super::validation::{ValRecord, validate_one_sample};
use crate::augment::Transform;
use crate::batch::{Batch, Loader, Sample, collate};
use crate::evaluate::evaluate_windows;
use crate::learner::{FinalSplit, FinishedRun, Trainable, source_revision};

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
    /// The best validation so far (`--keep best-val`); its tensors are `best.*` in the checkpoint.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    best: Option<BestState>,
}

/// An SGAN-family run: its arguments, data, models and generator step.
pub struct SganTrainer {
    args: SganArgs,
    arch: Architecture,
    cfg: SganConfig,
    data: SganData,
    iterations: u64,
    models: Models,
    /// Whether each iteration starts with a D step, and how it reads D's scores (the recipe's; a
    /// run without one never touches D's weights and draws nothing for it).
    discriminator: Option<Scores>,
    /// How the G step is computed (`--backend`).
    generator_step: Box<dyn GeneratorStep>,
    /// The best validated generator (`--keep best-val`) and its tensors.
    best: Option<(BestState, HashMap<String, Tensor>)>,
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
        ensure!(
            args.g_lr_final.is_none_or(|lr| lr > 0.0 && lr.is_finite()),
            "--g-lr-final must be finite and > 0"
        );
        ensure!(
            args.agent_variety_weight >= 0.0 && args.agent_variety_weight.is_finite(),
            "--agent-variety-weight must be finite and ≥ 0, got {}",
            args.agent_variety_weight
        );
        let qtc = args.qtc.config()?;
        let mut cfg = match arch {
            Architecture::Sgan => SganConfig::sgan_20vp_20(),
            _ => SganConfig::neurosym(),
        };
        cfg.pred_len = args.pred_len;
        cfg.decoding = args.decoding.into();
        cfg.noise_gate_speed = args.noise_gate_speed;
        ensure!(
            args.backend == Backend::Candle || args.discriminator == DiscriminatorArg::Off,
            "--discriminator {} needs --backend candle (the fast step has no adversarial term)",
            args.discriminator
                .to_possible_value()
                .map_or_else(String::new, |v| v.get_name().to_owned())
        );
        let data = SganData::load(args, &cfg, qtc, alpha_mode)?;
        // Social GAN: int(num_epochs * len(train scenes) / batch_size / d_steps), d_steps = 1.
        let iterations = args.run.iterations.unwrap_or_else(|| {
            (args.epochs * data.train.len() as f64 / args.batch_size as f64) as u64
        });
        ensure!(iterations > 0, "zero iterations");
        let models = Models::new(&cfg, args.g_lr, args.d_lr, rng)?;
        let generator_step: Box<dyn GeneratorStep> = match args.backend {
            Backend::Fast => Box::new(FastStep::new(&cfg, args.generator_recipe())),
            Backend::Candle => Box::new(CandleGeneratorStep {
                cfg: cfg.clone(),
                recipe: args.generator_recipe(),
            }),
        };
        Ok(Self {
            args: args.clone(),
            arch,
            cfg,
            data,
            iterations,
            models,
            discriminator: args.discriminator.scores(),
            generator_step,
            best: None,
        })
    }

    /// The model configuration.
    pub fn config(&self) -> &SganConfig {
        &self.cfg
    }

    /// The generator step's recipe constants of the run's arguments.
    pub fn generator_recipe(&self) -> GeneratorRecipe {
        self.args.generator_recipe()
    }

    /// The models (after the last step; a generator step that keeps its own copy of the weights
    /// writes them back only on validation, checkpoints and the model file).
    pub fn models(&self) -> &Models {
        &self.models
    }

    /// The augmentation of window `w`: its scale factor's logarithm uniform in `[-ln F, ln F]`
    /// (`--augment-speed F`), in `[0, ln F]` under `--augment-speed-up-only`, and no scale for a
    /// café window under `--augment-speed-skip-cafe`.
    fn draw_transform(&self, rng: &mut Rng, w: &SceneWindow) -> Transform {
        if self.args.augment_speed_skip_cafe && w.source == CAFE_SOURCE {
            return Transform::draw(rng, 1.0);
        }
        let l = self.args.augment_speed.ln();
        let low = if self.args.augment_speed_up_only {
            0.0
        } else {
            -l
        };
        Transform::draw_log_scale(rng, low, l)
    }

    /// The next batch of training scenes from `loader`, as tensors.
    fn next_batch(&self, loader: &mut Loader, rng: &mut Rng) -> Result<Batch> {
        let idx = loader.next_batch(rng);
        let batch: Vec<&Sample> = idx.iter().map(|&i| &self.data.train[i]).collect();
        if !self.args.augment {
            return collate(&batch, self.cfg.obs_len, self.cfg.pred_len, &Device::Cpu);
        }
        let moved: Vec<Sample> = batch
            .iter()
            .map(|s| Sample {
                window: self.draw_transform(rng, &s.window).window(&s.window),
                weights: s.weights.clone(),
            })
            .collect();
        let moved: Vec<&Sample> = moved.iter().collect();
        collate(&moved, self.cfg.obs_len, self.cfg.pred_len, &Device::Cpu)
    }

    /// The manifest's training recipe, with the validation history.
    fn manifest_recipe(
        &self,
        history: &[ValRecord],
    ) -> Result<BTreeMap<String, serde_json::Value>> {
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
            ("final_state", serde_json::json!(self.final_state())),
            ("backend", serde_json::to_value(a.backend)?),
            ("decoding", serde_json::to_value(a.decoding)?),
            ("augment", serde_json::json!(a.augment)),
            ("discriminator", serde_json::to_value(a.discriminator)?),
            ("val_history", serde_json::to_value(history)?),
        ] {
            recipe.insert(k.to_string(), v);
        }
        if a.noise_gate_speed > 0.0 {
            recipe.insert(
                "noise_gate_speed".into(),
                serde_json::json!(a.noise_gate_speed),
            );
        }
        if a.augment_speed > 1.0 {
            recipe.insert("augment_speed".into(), serde_json::json!(a.augment_speed));
        }
        if a.augment_speed_skip_cafe {
            recipe.insert("augment_speed_skip_cafe".into(), serde_json::json!(true));
        }
        if a.augment_speed_up_only {
            recipe.insert("augment_speed_up_only".into(), serde_json::json!(true));
        }
        if let Some(lr) = a.g_lr_final {
            recipe.insert("g_lr_final".into(), serde_json::json!(lr));
        }
        if a.agent_variety_weight > 0.0 {
            recipe.insert(
                "agent_variety_weight".into(),
                serde_json::json!(a.agent_variety_weight),
            );
        }
        Ok(recipe)
    }

    /// What the model file's tensors are, for the manifest.
    fn final_state(&self) -> String {
        match &self.best {
            Some((b, _)) => format!(
                "best validation ADE (best of {}, scene protocol): {:.4} / FDE {:.4} at iteration {}",
                self.args.eval_samples, b.ade, b.fde, b.iteration
            ),
            None => "last (as SGAN's g_state)".into(),
        }
    }

    /// The manifest of the current generator (the model file's, before the final metrics).
    fn manifest(
        &self,
        name: &str,
        created_at: f64,
        training: Option<TrainingInfo>,
    ) -> Result<Manifest> {
        Ok(Manifest {
            format_version: FORMAT_VERSION,
            name: name.to_string(),
            version: format!("{}-s{}", created_at as u64, self.args.run.seed),
            architecture: self.arch,
            config: serde_json::to_value(&self.cfg)?,
            time_step: 0.4,
            obs_len: self.cfg.obs_len,
            pred_len: self.cfg.pred_len,
            qtc: self.data.qtc,
            training,
            metrics: BTreeMap::new(),
            created_at,
            source_revision: source_revision(),
            purpose: None,
        })
    }

    /// Best-of-`--eval-samples` validation of the current generator through the serving
    /// predictor (scene protocol, the final evaluation's stream), and the best state kept.
    fn validate_best_of_k(&mut self, iteration: u64, rec: &mut ValRecord) -> Result<()> {
        let tensors = self.models.generator_tensors()?;
        let manifest = self.manifest("validation", 0.0, None)?;
        let bytes = neurosym_nets::model_file::model_file_bytes(&manifest, &tensors)?;
        let predictor = predictor_from_bytes("validation", &bytes)?;
        let s = evaluate_windows(
            predictor.as_ref(),
            &self.data.val_windows,
            &WindowConfig::sgan(self.args.pred_len),
            self.args.eval_samples,
            Protocol::Scene,
            self.args.run.seed,
            0,
        )?;
        (rec.ade_k, rec.fde_k) = (Some(s.ade), Some(s.fde));
        if self.best.as_ref().is_none_or(|(b, _)| s.ade < b.ade) {
            let copy = tensors
                .into_iter()
                .map(|(k, v)| Ok((k, v.copy()?)))
                .collect::<Result<HashMap<_, _>>>()?;
            let state = BestState {
                iteration,
                ade: s.ade,
                fde: s.fde,
            };
            self.best = Some((state, copy));
        }
        Ok(())
    }

    /// The manifest's description of the training data.
    fn data_description(&self) -> String {
        let eth_ucy = if self.args.dataset == "all" {
            "eth_ucy: union of the five train splits; validated on the union of the val splits"
                .to_string()
        } else {
            format!(
                "eth_ucy/{} leave-one-out: train on the other four scenes' train splits",
                self.args.dataset
            )
        };
        match self.args.cafe_repeat {
            0 => eth_ucy,
            r => format!("{eth_ucy}; plus the JRDB café's train windows ×{r} and its val windows"),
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
        let d = match self.args.discriminator {
            DiscriminatorArg::Relu => "discriminator trained every iteration",
            DiscriminatorArg::Linear => {
                "discriminator without its final ReLU (logit scores) trained every iteration"
            }
            DiscriminatorArg::Off => {
                "discriminator off: no D step and no adversarial term (the original's D is inert)"
            }
        };
        format!(
            "{} windows train, {} val, {} test; {} iterations; {:?} generator step; {d}",
            self.data.train.len(),
            self.data.val.len(),
            self.data.test_windows.len(),
            self.iterations,
            self.args.backend,
        )
    }

    fn step(&mut self, iteration: u64, loader: &mut Loader, rng: &mut Rng) -> Result<StepLosses> {
        let mut losses = StepLosses::default();
        if let Some(scores) = self.discriminator {
            let b = self.next_batch(loader, rng)?;
            losses.d = discriminator_step(&mut self.models, &b, &self.cfg, scores, rng)?;
        }
        let b = self.next_batch(loader, rng)?;
        if let Some(end) = self.args.g_lr_final {
            let lr = cosine_lr(self.args.g_lr, end, iteration, self.iterations);
            self.models.opt_g.set_lr(lr);
        }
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
        let mut rec = ValRecord {
            iteration,
            ade,
            fde,
            d_loss: last.d,
            g_l2: last.g_l2,
            g_adv: last.g_adv,
            ade_k: None,
            fde_k: None,
        };
        if self.args.keep == KeepArg::BestVal {
            self.validate_best_of_k(iteration, &mut rec)?;
        }
        Ok(rec)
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
            best: self.best.as_ref().map(|(b, _)| b.clone()),
        };
        let mut tensors = self.models.checkpoint_tensors()?;
        if let Some((_, best)) = &self.best {
            tensors.extend(best.iter().map(|(k, v)| (format!("best.{k}"), v.clone())));
        }
        Ok((tensors, meta))
    }

    fn restore(&mut self, tensors: &HashMap<String, Tensor>, meta: &SganMeta) -> Result<()> {
        self.models
            .restore(tensors, meta.opt_g_steps, meta.opt_d_steps)?;
        self.best = match &meta.best {
            Some(b) => Some((
                b.clone(),
                b.restore(tensors, &self.models.generator_tensors()?)?,
            )),
            None => None,
        };
        self.generator_step.reload(&self.models)
    }

    fn model_file(
        &mut self,
        run: &FinishedRun<'_, ValRecord>,
    ) -> Result<(Manifest, HashMap<String, Tensor>)> {
        self.generator_step.sync(&mut self.models)?;
        let training = TrainingInfo {
            data: self.data_description(),
            train_scenes: self.data.train_scenes.clone(),
            train_windows: self.data.train.len(),
            seed: self.args.run.seed,
            iterations: run.iterations,
            batch_size: self.args.batch_size,
            seconds: run.seconds,
            recipe: self.manifest_recipe(run.history)?,
        };
        let manifest = self.manifest(&run.name, run.created_at, Some(training))?;
        let tensors = match &self.best {
            Some((_, best)) => best.clone(),
            None => self.models.generator_tensors()?,
        };
        Ok((manifest, tensors))
    }

    /// Best of `--eval-samples`, scene protocol, through the same loader and predictor the server
    /// and `eval` use. The test split is sampled with the stream `neurosym-train eval --dataset
    /// <scene>` uses (one per scene), so `eval --seed <seed>` on the written file reproduces the
    /// manifest's test numbers.
    fn evaluate_final(
        &self,
        bytes: &[u8],
        manifest: &Manifest,
        split: &str,
    ) -> Result<Option<FinalSplit>> {
        let (windows, stream) = if split == "val" {
            (&self.data.val_windows, 0)
        } else {
            let scene = self.args.dataset.parse::<EthUcyScene>();
            (&self.data.test_windows, scene.map_or(0, |s| s as u64))
        };
        if windows.is_empty() {
            return Ok(None);
        }
        let predictor = predictor_from_bytes(&manifest.name, bytes)?;
        let s = evaluate_windows(
            predictor.as_ref(),
            windows,
            &WindowConfig::sgan(self.args.pred_len),
            self.args.eval_samples,
            Protocol::Scene,
            self.args.run.seed,
            stream,
        )?;
        Ok(Some(FinalSplit {
            line: serde_json::to_string(&s)?,
            summary: s,
            in_recipe: false,
        }))
    }
}
