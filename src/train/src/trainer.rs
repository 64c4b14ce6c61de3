//! `neurosym-train train`: the SGAN training loop (spec §6.6–6.7) for SGAN, NeuroSyM-SGAN and the
//! constant-alpha ablation, with checkpoints that resume bit-for-bit.
//!
//! One iteration is one discriminator step then one generator step, each on a fresh batch of
//! `batch_size` scenes. D: bce(real, y_r) + bce(fake, 0) with y_r ~ U(0.7, 1.2). G: variety loss
//! (best of `best_k` samples in the batch dimension, relative displacements) × `l2_weight` plus the
//! adversarial bce(fake of the last sample, y_g), y_g ~ U(0.7, 1.2), gradient 2-norm clipped at
//! `clip_g`. Adam (torch semantics, no weight decay), separate variables and optimisers for G and D.
//! Initialisation follows SGAN (Kaiming-normal Linear weights, U(±1/√fan_in) biases, U(±1/√h) LSTM),
//! drawn from the run's seeded RNG so the run is reproducible.
//!
//! State that a checkpoint holds: G and D variables, both Adam moments and step counts, the RNG
//! state, the loader's permutation and position, the iteration, the validation history and the wall
//! time so far. A run killed at any moment and restarted with `--resume` continues from its last
//! checkpoint and ends with the same model file as an uninterrupted run (single-threaded CPU).

use std::collections::{BTreeMap, HashMap};
use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail, ensure};
use candle_core::{DType, Device, Tensor, Var};
use candle_nn::{VarBuilder, VarMap};
use neurosym_core::dataset::{EthUcyScene, Split, data_root};
use neurosym_core::metrics::{MetricSummary, Protocol};
use neurosym_core::qtc::{Calculus, CndRule, Q12Rule, QtcConfig};
use neurosym_core::rng::Rng;
use neurosym_core::window::{SceneWindow, WindowConfig, WindowSet};
use neurosym_nets::init::redraw_in_name_order;
use neurosym_nets::loader::predictor_from_bytes;
use neurosym_nets::model_file::{
    AlphaMode, FORMAT_VERSION, Manifest, QtcSettings, TrainingInfo, unix_now, write_model_file,
};
use neurosym_nets::optim::{Adam, AdamConfig};
use neurosym_nets::predictor::Architecture;
use neurosym_nets::sgan::{
    Discriminator, Generator, Pooling, SganConfig, discriminator_loss, generator_adversarial_loss,
    l2_loss_samples, relative_to_abs, variety_loss,
};
use neurosym_nets::sgan_predictor::PairWeighting;
use serde::{Deserialize, Serialize};

use crate::batch::{Batch, Loader, Sample, collate, make_samples, mean_neighbour_weight};
use crate::checkpoint::{
    self, RunFiles, WallClock, due, model_name, progress_bar, tensors_with_prefix,
};
use crate::evaluate::evaluate_windows;

/// Arguments of `neurosym-train train`.
#[derive(Debug, Clone, clap::Args, Serialize, Deserialize)]
pub struct TrainArgs {
    /// Architecture: sgan, neurosym-sgan or neurosym-sgan-const; or darnn / neurosym-darnn (with
    /// --dataset jrdb-cafe and the --darnn-* flags; docs/darnn.md).
    #[arg(long, default_value = "neurosym-sgan")]
    pub arch: String,
    /// Held-out scene (train on the other four, leave-one-out), or `all` (train on the union of the
    /// five train splits, validate on the union of the val splits; no test split).
    #[arg(long)]
    pub dataset: String,
    /// Predicted steps (8 or 12).
    #[arg(long, default_value_t = 12)]
    pub pred_len: usize,
    /// Seed of everything random in the run (init, batches, noise, labels).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Iterations (one D step + one G step); default int(epochs × train scenes / batch size).
    #[arg(long)]
    pub iterations: Option<u64>,
    /// Epochs, used when --iterations is absent.
    #[arg(long, default_value_t = 200.0)]
    pub epochs: f64,
    /// Scenes per batch.
    #[arg(long, default_value_t = 64)]
    pub batch_size: usize,
    /// QTC calculus of the alpha weights (b, c, bc, c2).
    #[arg(long, default_value = "c")]
    pub qtc_calculus: String,
    /// QTC threshold q in metres per step.
    #[arg(long, default_value_t = neurosym_core::qtc::DEFAULT_THRESHOLD)]
    pub qtc_threshold: f64,
    /// CND rule behind alpha: dominance or continuity.
    #[arg(long, default_value = "dominance")]
    pub cnd_rule: String,
    /// q1/q2 rule: projection or distance.
    #[arg(long, default_value = "projection")]
    pub q12: String,
    /// Constant weight of neurosym-sgan-const (default: mean neighbour alpha over the training set).
    #[arg(long)]
    pub alpha_constant: Option<f32>,
    /// Generator learning rate.
    #[arg(long, default_value_t = 1e-4)]
    pub g_lr: f64,
    /// Discriminator learning rate.
    #[arg(long, default_value_t = 1e-3)]
    pub d_lr: f64,
    /// Generator gradient-norm clip (0 = off).
    #[arg(long, default_value_t = 2.0)]
    pub clip_g: f64,
    /// Samples of the variety loss.
    #[arg(long, default_value_t = 20)]
    pub best_k: usize,
    /// Weight of the variety (L2) loss.
    #[arg(long, default_value_t = 1.0)]
    pub l2_weight: f64,
    /// Validate (one sample, as SGAN's check_accuracy) every N iterations.
    #[arg(long, default_value_t = 300)]
    pub val_every: u64,
    /// Write a checkpoint every N iterations.
    #[arg(long, default_value_t = 100)]
    pub checkpoint_every: u64,
    /// The model file to write.
    #[arg(long)]
    pub out: PathBuf,
    /// Directory of the checkpoint and the log (default: `<out>.run/`).
    #[arg(long)]
    pub run_dir: Option<PathBuf>,
    /// Continue from the run directory's checkpoint.
    #[arg(long)]
    #[serde(skip)]
    pub resume: bool,
    /// Stop (as if killed) right after the checkpoint of this iteration; for testing resume.
    #[arg(long, hide = true)]
    #[serde(skip)]
    pub stop_after: Option<u64>,
    /// Use at most this many windows of each split (tiny runs and tests).
    #[arg(long)]
    pub max_windows: Option<usize>,
    /// Final evaluation: none, val, or val,test (best-of-`eval_samples`, scene protocol).
    #[arg(long, default_value = "val,test")]
    pub final_eval: String,
    /// Samples of the final evaluation.
    #[arg(long, default_value_t = 20)]
    pub eval_samples: usize,
    /// Data root (eth_ucy/, jrdb/); default $NEUROSYM_DATA or ../shared/datasets.
    #[arg(long, env = "NEUROSYM_DATA")]
    #[serde(skip)]
    pub data_root: Option<PathBuf>,
    /// Show no progress bar.
    #[arg(long)]
    #[serde(skip)]
    pub quiet: bool,
    // DA-RNN only (`--arch darnn|neurosym-darnn`, docs/darnn.md). Not serialised, so SGAN runs'
    // checkpoint arguments (and their resume check) are unchanged.
    /// DA-RNN: windows per batch.
    #[arg(long, default_value_t = 5)]
    #[serde(skip)]
    pub darnn_batch_size: usize,
    /// DA-RNN: epochs, used when --iterations is absent (iterations = epochs × ⌊train / batch⌋).
    #[arg(long, default_value_t = 80.0)]
    #[serde(skip)]
    pub darnn_epochs: f64,
    /// DA-RNN: initial learning rate of both Adams.
    #[arg(long, default_value_t = 1e-3)]
    #[serde(skip)]
    pub darnn_lr: f64,
    /// DA-RNN: staircase learning-rate decay factor.
    #[arg(long, default_value_t = 0.99)]
    #[serde(skip)]
    pub darnn_lr_decay: f64,
    /// DA-RNN: batches between learning-rate decays.
    #[arg(long, default_value_t = 1000)]
    #[serde(skip)]
    pub darnn_decay_every: u64,
    /// DA-RNN: global-norm gradient clip per group (encoder, decoder); 0 = off.
    #[arg(long, default_value_t = 5.0)]
    #[serde(skip)]
    pub darnn_clip: f64,
    /// DA-RNN: encoder and decoder hidden size (m = p).
    #[arg(long, default_value_t = 256)]
    #[serde(skip)]
    pub darnn_hidden: usize,
    /// DA-RNN: the ablation without input attention (the encoder reads the raw series).
    #[arg(long)]
    #[serde(skip)]
    pub darnn_no_input_attention: bool,
    /// DA-RNN: cluster radius, metres.
    #[arg(long, default_value_t = 3.7)]
    #[serde(skip)]
    pub darnn_radius: f64,
    /// DA-RNN: members per cluster n*.
    #[arg(long, default_value_t = 27)]
    #[serde(skip)]
    pub darnn_n_star: usize,
    /// DA-RNN: observed frames T.
    #[arg(long, default_value_t = 5)]
    #[serde(skip)]
    pub darnn_obs_len: usize,
}

/// One validation record.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct ValRecord {
    iteration: u64,
    ade: f64,
    fde: f64,
    d_loss: f64,
    g_l2: f64,
    g_adv: f64,
}

/// The checkpoint's JSON metadata.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct CheckpointMeta {
    args: serde_json::Value,
    iteration: u64,
    rng: [u64; 4],
    loader: Loader,
    opt_g_steps: u64,
    opt_d_steps: u64,
    history: Vec<ValRecord>,
    elapsed_s: f64,
    alpha_constant: Option<f32>,
}

const CHECKPOINT_KEY: &str = "neurosym.checkpoint";

fn parse_arch(s: &str) -> Result<(Architecture, AlphaMode)> {
    Ok(match s {
        "sgan" => (Architecture::Sgan, AlphaMode::None),
        "neurosym-sgan" => (Architecture::NeurosymSgan, AlphaMode::Cnd),
        "neurosym-sgan-const" => (Architecture::NeurosymSganConst, AlphaMode::Constant),
        other => bail!("--arch {other:?}: expected sgan, neurosym-sgan or neurosym-sgan-const"),
    })
}

/// The QTC settings of a run (`--qtc-*`, `--cnd-rule`, `--q12`), validated; the SGAN and DA-RNN
/// trainers share them.
pub(crate) fn qtc_config(args: &TrainArgs) -> Result<QtcConfig> {
    let calculus: Calculus = args
        .qtc_calculus
        .parse()
        .map_err(|e| anyhow::anyhow!("--qtc-calculus: {e}"))?;
    let cnd_rule = match args.cnd_rule.as_str() {
        "dominance" => CndRule::Dominance,
        "continuity" => CndRule::Continuity,
        other => bail!("--cnd-rule {other:?}: expected dominance or continuity"),
    };
    let q12_rule = match args.q12.as_str() {
        "projection" => Q12Rule::Projection,
        "distance" => Q12Rule::Distance,
        other => bail!("--q12 {other:?}: expected projection or distance"),
    };
    let cfg = QtcConfig {
        calculus,
        threshold: args.qtc_threshold,
        q12_rule,
        cnd_rule,
        ..QtcConfig::default()
    };
    cfg.validate()
        .map_err(|e| anyhow::anyhow!("QTC settings: {e}"))?;
    Ok(cfg)
}

/// Training and validation windows, and test windows when a scene is held out.
/// Train, val and test windows of a run, and the scenes whose train splits were used.
struct Splits {
    train: Vec<SceneWindow>,
    val: Vec<SceneWindow>,
    test: Vec<SceneWindow>,
    train_scenes: Vec<String>,
}

fn load_splits(args: &TrainArgs, wcfg: WindowConfig) -> Result<Splits> {
    let root = data_root(args.data_root.as_deref());
    let limit = |mut w: Vec<SceneWindow>| {
        if let Some(m) = args.max_windows {
            w.truncate(m);
        }
        w
    };
    if args.dataset == "all" {
        // The union of the five train (val) splits: every recording's train (val) file once.
        let mut by_split = Vec::new();
        for split in [Split::Train, Split::Val] {
            let mut files: BTreeMap<std::ffi::OsString, PathBuf> = BTreeMap::new();
            for scene in EthUcyScene::ALL {
                for f in scene.split_files(&root, split)? {
                    if let Some(name) = f.file_name() {
                        files.entry(name.to_owned()).or_insert(f);
                    }
                }
            }
            by_split.push(WindowSet::from_files(files.into_values().collect(), wcfg)?.windows);
        }
        let val = by_split.pop().unwrap_or_default();
        let train = by_split.pop().unwrap_or_default();
        let names = EthUcyScene::ALL
            .iter()
            .map(|s| s.name().to_string())
            .collect();
        Ok(Splits {
            train: limit(train),
            val: limit(val),
            test: Vec::new(),
            train_scenes: names,
        })
    } else {
        let scene: EthUcyScene = args.dataset.parse()?;
        let load = |split| {
            WindowSet::eth_ucy(&root, scene, split, wcfg).with_context(|| {
                format!("loading {scene} {} from {}", split.name(), root.display())
            })
        };
        let names = EthUcyScene::ALL
            .iter()
            .filter(|s| **s != scene)
            .map(|s| s.name().to_string())
            .collect();
        Ok(Splits {
            train: limit(load(Split::Train)?.windows),
            val: limit(load(Split::Val)?.windows),
            test: limit(load(Split::Test)?.windows),
            train_scenes: names,
        })
    }
}

/// Re-draws every variable of a VarMap with SGAN's init from the run's RNG, in name order.
fn reinit(varmap: &VarMap, rng: &mut Rng) -> Result<()> {
    let data = varmap
        .data()
        .lock()
        .map_err(|_| anyhow::anyhow!("varmap lock poisoned"))?;
    redraw_in_name_order(&data, rng, |name, dims, shapes, rng| {
        let n: usize = dims.iter().product();
        let lstm = ["weight_ih_l0", "weight_hh_l0", "bias_ih_l0", "bias_hh_l0"]
            .iter()
            .any(|s| name.ends_with(s));
        Ok(if lstm {
            let bound = 1.0 / ((dims[0] / 4) as f64).sqrt();
            (0..n).map(|_| rng.uniform(-bound, bound) as f32).collect()
        } else if name.ends_with(".weight") {
            let std = (2.0 / dims[1] as f64).sqrt();
            (0..n).map(|_| (rng.normal() * std) as f32).collect()
        } else if let Some(prefix) = name.strip_suffix(".bias") {
            let fan_in = shapes
                .get(&format!("{prefix}.weight"))
                .map(|d| d[1])
                .context("bias without weight")?;
            let bound = 1.0 / (fan_in as f64).sqrt();
            (0..n).map(|_| rng.uniform(-bound, bound) as f32).collect()
        } else {
            bail!("no init rule for variable {name}");
        })
    })
}

/// Every variable of `varmap`, in name order.
fn named_vars(varmap: &VarMap) -> Result<Vec<(String, Var)>> {
    checkpoint::named_vars(varmap, "")
}

fn noise(rng: &mut Rng, k: usize, scenes: usize, dim: usize) -> Result<Tensor> {
    let mut z = vec![0f32; k * scenes * dim];
    rng.fill_normal_f32(&mut z);
    Ok(Tensor::from_vec(z, (k, scenes, dim), &Device::Cpu)?)
}

/// Social GAN's `check_accuracy` (one sample): mean per-step and final displacement over agents.
fn validate_one_sample(
    g: &Generator,
    val: &[&Sample],
    cfg: &SganConfig,
    rng: &mut Rng,
) -> Result<(f64, f64)> {
    let (mut ade, mut fde, mut n) = (0f64, 0f64, 0usize);
    for chunk in val.chunks(64) {
        let b = collate(chunk, cfg.obs_len, cfg.pred_len, &Device::Cpu)?;
        let z = noise(rng, 1, b.scenes.num_scenes(), cfg.noise_dim)?;
        let fake_rel = g.forward(&b.obs_traj, &b.obs_rel, &b.scenes, b.weights.as_ref(), &z)?;
        let fake = relative_to_abs(&fake_rel, &b.obs_traj.get(cfg.obs_len - 1)?)?;
        // (T, n, 2) -> (T, n)
        let d = (fake - &b.pred_gt)?.sqr()?.sum(2)?.sqrt()?;
        ade += d.sum_all()?.to_scalar::<f32>()? as f64;
        fde += d.get(cfg.pred_len - 1)?.sum_all()?.to_scalar::<f32>()? as f64;
        n += b.scenes.num_agents();
    }
    Ok((
        ade / (n * cfg.pred_len).max(1) as f64,
        fde / n.max(1) as f64,
    ))
}

/// Generator and discriminator with their variables and optimisers: the state one iteration updates.
pub struct Models {
    g: Generator,
    d: Discriminator,
    g_vars: VarMap,
    d_vars: VarMap,
    opt_g: Adam,
    opt_d: Adam,
}

impl Models {
    /// Builds G and D for `cfg` with SGAN's init drawn from `rng`, and their Adam optimisers.
    pub fn new(cfg: &SganConfig, g_lr: f64, d_lr: f64, rng: &mut Rng) -> Result<Self> {
        let dev = Device::Cpu;
        let g_vars = VarMap::new();
        let g = Generator::new(cfg, VarBuilder::from_varmap(&g_vars, DType::F32, &dev))?;
        let d_vars = VarMap::new();
        let d = Discriminator::new(cfg, VarBuilder::from_varmap(&d_vars, DType::F32, &dev))?;
        reinit(&g_vars, rng)?;
        reinit(&d_vars, rng)?;
        let adam = |lr| AdamConfig {
            lr,
            ..AdamConfig::default()
        };
        let opt_g = Adam::new(named_vars(&g_vars)?, adam(g_lr))?;
        let opt_d = Adam::new(named_vars(&d_vars)?, adam(d_lr))?;
        Ok(Self {
            g,
            d,
            g_vars,
            d_vars,
            opt_g,
            opt_d,
        })
    }

    /// One training iteration: a D step on `d_batch`, then a G step on `g_batch`; returns the
    /// D loss and the G variety and adversarial losses.
    pub fn iteration(
        &mut self,
        d_batch: &Batch,
        g_batch: &Batch,
        cfg: &SganConfig,
        args: &TrainArgs,
        rng: &mut Rng,
    ) -> Result<(f64, f64, f64)> {
        let d = d_step(self, d_batch, cfg, rng)?;
        let (l2, adv) = g_step(self, g_batch, cfg, args, rng)?;
        Ok((d, l2, adv))
    }
}

/// Losses of one iteration.
struct StepLosses {
    d: f64,
    g_l2: f64,
    g_adv: f64,
}

fn d_step(m: &mut Models, b: &Batch, cfg: &SganConfig, rng: &mut Rng) -> Result<f64> {
    let z = noise(rng, 1, b.scenes.num_scenes(), cfg.noise_dim)?;
    let fake_rel =
        m.g.forward(&b.obs_traj, &b.obs_rel, &b.scenes, b.weights.as_ref(), &z)?
            .detach();
    let fake = relative_to_abs(&fake_rel, &b.obs_traj.get(cfg.obs_len - 1)?)?;
    let traj_real = Tensor::cat(&[&b.obs_traj, &b.pred_gt], 0)?;
    let traj_real_rel = Tensor::cat(&[&b.obs_rel, &b.pred_gt_rel], 0)?;
    let traj_fake = Tensor::cat(&[&b.obs_traj, &fake], 0)?;
    let traj_fake_rel = Tensor::cat(&[&b.obs_rel, &fake_rel], 0)?;
    let logits_fake = m.d.forward_logits(&traj_fake, &traj_fake_rel, &b.scenes)?;
    let logits_real = m.d.forward_logits(&traj_real, &traj_real_rel, &b.scenes)?;
    let y_real = rng.uniform(0.7, 1.2) as f32;
    let loss = discriminator_loss(&logits_real.relu()?, &logits_fake.relu()?, y_real)?;
    if all_negative(&logits_real)? && all_negative(&logits_fake)? {
        // D is inert on this batch: every gradient is exactly zero (see
        // Discriminator::forward_logits). Step with explicit zeros, which is what the backward
        // would have produced (D's moments decay), without paying for it.
        m.opt_d.step_with_zero_gradients()?;
    } else {
        m.opt_d.step(&loss.backward()?, None)?;
    }
    Ok(loss.to_scalar::<f32>()? as f64)
}

/// Whether every element is < 0 (strictly: candle's ReLU passes gradient at 0).
fn all_negative(t: &Tensor) -> Result<bool> {
    Ok(t.flatten_all()?.max(0)?.to_scalar::<f32>()? < 0.0)
}

fn g_step(
    m: &mut Models,
    b: &Batch,
    cfg: &SganConfig,
    args: &TrainArgs,
    rng: &mut Rng,
) -> Result<(f64, f64)> {
    let z = noise(rng, args.best_k, b.scenes.num_scenes(), cfg.noise_dim)?;
    let y_fake = rng.uniform(0.7, 1.2) as f32;
    let (l2, adv, adv_inert) = g_losses(m, b, cfg, args.l2_weight, &z, y_fake)?;
    // Where D is inert on the fake batch the adversarial gradient is exactly zero; adding it
    // changes no bit of the sum, so only the variety loss is back-propagated.
    let loss = if adv_inert { l2.clone() } else { (&l2 + &adv)? };
    let clip = (args.clip_g > 0.0).then_some(args.clip_g);
    m.opt_g.step(&loss.backward()?, clip)?;
    Ok((
        l2.to_scalar::<f32>()? as f64,
        adv.to_scalar::<f32>()? as f64,
    ))
}

/// The G losses (variety × `l2_weight`, adversarial) for noise `z` `(k, S, noise_dim)`.
///
/// The variety loss is a min over the k samples per scene, so its gradient is the gradient of the
/// winning sample alone. All k are decoded without a graph (detached context) to find the winners;
/// then only the winner of each scene and the last sample (the adversarial term uses the last of
/// the k samples, as Social GAN) are decoded with gradients. Same loss and gradient as
/// back-propagating through all k samples, up to f32 summation order (tested against
/// [`g_losses_all_k`]); docs/training.md.
fn g_losses(
    m: &Models,
    b: &Batch,
    cfg: &SganConfig,
    l2_weight: f64,
    z: &Tensor,
    y_fake: f32,
) -> Result<(Tensor, Tensor, bool)> {
    let n = b.scenes.num_agents();
    let s = b.scenes.num_scenes();
    let (k, _, d) = z.dims3()?;
    let final_h = m.g.encode(&b.obs_rel)?;
    let ctx =
        m.g.context(&final_h, &b.obs_traj, &b.scenes, b.weights.as_ref())?;
    let last_obs_rel = b.obs_rel.get(cfg.obs_len - 1)?;
    let all_rel =
        m.g.decode(&ctx.detach(), z, &b.scenes, &last_obs_rel)?
            .detach();
    // (k, n) -> (k, S)
    let per_scene = b
        .scenes
        .scene_sums(&l2_loss_samples(&all_rel, &b.pred_gt_rel, None)?)?
        .to_vec2::<f32>()?;
    let zv = z.to_vec3::<f32>()?;
    let mut z_pick = Vec::with_capacity(2 * s * d);
    for scene in 0..s {
        // The first minimum, as torch.min.
        let best = (0..k).fold(0, |best, j| {
            if per_scene[j][scene] < per_scene[best][scene] {
                j
            } else {
                best
            }
        });
        z_pick.extend_from_slice(&zv[best][scene]);
    }
    for z_last in &zv[k - 1] {
        z_pick.extend_from_slice(z_last);
    }
    let z_pick = Tensor::from_vec(z_pick, (2, s, d), &Device::Cpu)?;
    // (pred_len, 2·n, 2): the winners, then the last sample
    let picked_rel = m.g.decode(&ctx, &z_pick, &b.scenes, &last_obs_rel)?;
    let best_rel = picked_rel.narrow(1, 0, n)?;
    let l2 = (variety_loss(&best_rel, &b.pred_gt_rel, None, &b.scenes)? * l2_weight)?;
    let last_rel = picked_rel.narrow(1, n, n)?;
    let (adv, inert) = adversarial(m, b, cfg, &last_rel, y_fake)?;
    Ok((l2, adv, inert))
}

/// The adversarial G loss of one sample `fake_rel` `(pred_len, n, 2)`, and whether D is inert on
/// it (every logit < 0, so its gradient is exactly zero).
fn adversarial(
    m: &Models,
    b: &Batch,
    cfg: &SganConfig,
    fake_rel: &Tensor,
    y_fake: f32,
) -> Result<(Tensor, bool)> {
    let fake = relative_to_abs(fake_rel, &b.obs_traj.get(cfg.obs_len - 1)?)?;
    let traj_fake = Tensor::cat(&[&b.obs_traj, &fake], 0)?;
    let traj_fake_rel = Tensor::cat(&[&b.obs_rel, fake_rel], 0)?;
    let logits = m.d.forward_logits(&traj_fake, &traj_fake_rel, &b.scenes)?;
    let inert = all_negative(&logits)?;
    Ok((generator_adversarial_loss(&logits.relu()?, y_fake)?, inert))
}

/// [`g_losses`] the direct way, back-propagating through all k samples: the reference its test
/// compares against.
#[cfg(test)]
fn g_losses_all_k(
    m: &Models,
    b: &Batch,
    cfg: &SganConfig,
    l2_weight: f64,
    z: &Tensor,
    y_fake: f32,
) -> Result<(Tensor, Tensor)> {
    let n = b.scenes.num_agents();
    let k = z.dim(0)?;
    let final_h = m.g.encode(&b.obs_rel)?;
    let ctx =
        m.g.context(&final_h, &b.obs_traj, &b.scenes, b.weights.as_ref())?;
    // (pred_len, k·n, 2), sample-major
    let fake_rel =
        m.g.decode(&ctx, z, &b.scenes, &b.obs_rel.get(cfg.obs_len - 1)?)?;
    let l2 = (variety_loss(&fake_rel, &b.pred_gt_rel, None, &b.scenes)? * l2_weight)?;
    let last_rel = fake_rel.narrow(1, (k - 1) * n, n)?;
    let (adv, _) = adversarial(m, b, cfg, &last_rel, y_fake)?;
    Ok((l2, adv))
}

fn save_checkpoint(path: &Path, m: &Models, meta: &CheckpointMeta) -> Result<()> {
    let mut all = tensors_with_prefix(&named_vars(&m.g_vars)?, "g.");
    all.extend(tensors_with_prefix(&named_vars(&m.d_vars)?, "d."));
    all.extend(m.opt_g.state_tensors("opt_g."));
    all.extend(m.opt_d.state_tensors("opt_d."));
    checkpoint::write_checkpoint(path, CHECKPOINT_KEY, &all, meta)
}

fn load_checkpoint(path: &Path, m: &mut Models) -> Result<CheckpointMeta> {
    let (meta, tensors): (CheckpointMeta, _) = checkpoint::read_checkpoint(path, CHECKPOINT_KEY)?;
    checkpoint::restore_vars(&tensors, "g.", named_vars(&m.g_vars)?)?;
    checkpoint::restore_vars(&tensors, "d.", named_vars(&m.d_vars)?)?;
    m.opt_g.load_state("opt_g.", &tensors, meta.opt_g_steps)?;
    m.opt_d.load_state("opt_d.", &tensors, meta.opt_d_steps)?;
    Ok(meta)
}

/// What a finished run reports.
#[derive(Debug, Clone, Serialize)]
pub struct TrainOutcome {
    /// The model file written.
    pub out: PathBuf,
    /// Iterations run in total.
    pub iterations: u64,
    /// Wall seconds in total (across resumes).
    pub seconds: f64,
    /// Final metrics (`val`, `test`).
    pub metrics: BTreeMap<String, MetricSummary>,
}

/// Runs (or resumes) a training run and writes the model file.
pub fn train(args: &TrainArgs) -> Result<TrainOutcome> {
    if crate::darnn::trainer::is_darnn_arch(&args.arch) {
        return crate::darnn::trainer::train(args);
    }
    let (arch, alpha_mode) = parse_arch(&args.arch)?;
    ensure!(
        args.batch_size > 0 && args.best_k > 0 && args.val_every > 0 && args.checkpoint_every > 0,
        "--batch-size, --best-k, --val-every and --checkpoint-every must be positive"
    );
    let qtc = qtc_config(args)?;
    let mut cfg = match arch {
        Architecture::Sgan => SganConfig::sgan_20vp_20(),
        _ => SganConfig::neurosym(),
    };
    cfg.pred_len = args.pred_len;
    let wcfg = WindowConfig::sgan(args.pred_len);
    let mut run = RunFiles::open(args)?;
    let args_json = serde_json::to_value(args)?;

    let Splits {
        train: train_w,
        val: val_w,
        test: test_w,
        train_scenes,
    } = load_splits(args, wcfg)?;
    ensure!(
        !train_w.is_empty() && !val_w.is_empty(),
        "empty training or validation split"
    );
    // Weights with the CND alpha first (also the source of the ablation's constant).
    let cnd_settings = QtcSettings {
        config: qtc,
        alpha_mode: AlphaMode::Cnd,
        alpha_constant: None,
    };
    let uses_qtc = cfg.pooling == Pooling::NeuroSym;
    let cnd_weighting = if uses_qtc {
        Some(PairWeighting::new(&cnd_settings)?)
    } else {
        None
    };
    let mut train_s = make_samples(train_w, cfg.obs_len, cnd_weighting.as_ref())?;
    let settings = match alpha_mode {
        AlphaMode::Cnd => Some(cnd_settings),
        AlphaMode::Constant => {
            let c = match args.alpha_constant {
                Some(c) => c,
                None => mean_neighbour_weight(&train_s, cfg.obs_len)
                    .context("no neighbour pairs for the constant")?,
            };
            Some(QtcSettings {
                config: qtc,
                alpha_mode: AlphaMode::Constant,
                alpha_constant: Some(c),
            })
        }
        AlphaMode::None => None,
    };
    let weighting = match &settings {
        Some(s) if s.alpha_mode == AlphaMode::Constant => {
            let w = PairWeighting::new(s)?;
            let windows: Vec<SceneWindow> = train_s.into_iter().map(|s| s.window).collect();
            train_s = make_samples(windows, cfg.obs_len, Some(&w))?;
            Some(w)
        }
        Some(_) => cnd_weighting,
        None => None,
    };
    let val_s = make_samples(val_w.clone(), cfg.obs_len, weighting.as_ref())?;
    let iterations = args.iterations.unwrap_or_else(|| {
        // Social GAN: int(num_epochs * len(train scenes) / batch_size / d_steps), d_steps = 1.
        (args.epochs * train_s.len() as f64 / args.batch_size as f64) as u64
    });
    ensure!(iterations > 0, "zero iterations");

    // Models, init from the run RNG, optimisers.
    let dev = Device::Cpu;
    let mut rng = Rng::new(args.seed);
    let mut m = Models::new(&cfg, args.g_lr, args.d_lr, &mut rng)?;
    let mut meta = CheckpointMeta {
        args: args_json.clone(),
        iteration: 0,
        rng: rng.state(),
        loader: Loader::new(train_s.len(), args.batch_size),
        opt_g_steps: 0,
        opt_d_steps: 0,
        history: Vec::new(),
        elapsed_s: 0.0,
        alpha_constant: settings.and_then(|s| s.alpha_constant),
    };
    if run.resuming(args)? {
        let saved = load_checkpoint(&run.checkpoint, &mut m)?;
        run.ensure_same_args(&saved.args, &args_json)?;
        rng = Rng::from_state(saved.rng);
        meta = saved;
        writeln!(run.log, "resumed at iteration {}", meta.iteration)?;
    } else {
        writeln!(
            run.log,
            "start: {} windows train, {} val, {} test; {iterations} iterations; args {}",
            train_s.len(),
            val_s.len(),
            test_w.len(),
            args_json
        )?;
    }

    let bar = progress_bar(args, iterations, meta.iteration);
    let clock = WallClock::start(meta.elapsed_s);
    let mut last = StepLosses {
        d: 0.0,
        g_l2: 0.0,
        g_adv: 0.0,
    };
    while meta.iteration < iterations {
        let idx = meta.loader.next_batch(&mut rng);
        let batch: Vec<&Sample> = idx.iter().map(|&i| &train_s[i]).collect();
        let b = collate(&batch, cfg.obs_len, cfg.pred_len, &dev)?;
        last.d = d_step(&mut m, &b, &cfg, &mut rng)?;
        let idx = meta.loader.next_batch(&mut rng);
        let batch: Vec<&Sample> = idx.iter().map(|&i| &train_s[i]).collect();
        let b = collate(&batch, cfg.obs_len, cfg.pred_len, &dev)?;
        (last.g_l2, last.g_adv) = g_step(&mut m, &b, &cfg, args, &mut rng)?;
        meta.iteration += 1;
        bar.inc(1);
        ensure!(
            last.d.is_finite() && last.g_l2.is_finite() && last.g_adv.is_finite(),
            "loss diverged at iteration {}",
            meta.iteration
        );
        if due(meta.iteration, args.val_every, iterations) {
            // Own RNG stream per validation, so validation never shifts the training stream.
            let mut vrng = Rng::with_stream(args.seed, 1_000_000 + meta.iteration);
            let vs: Vec<&Sample> = val_s.iter().collect();
            let (ade, fde) = validate_one_sample(&m.g, &vs, &cfg, &mut vrng)?;
            let rec = ValRecord {
                iteration: meta.iteration,
                ade,
                fde,
                d_loss: last.d,
                g_l2: last.g_l2,
                g_adv: last.g_adv,
            };
            bar.set_message(format!("val ADE {ade:.3} FDE {fde:.3}"));
            writeln!(run.log, "{}", serde_json::to_string(&rec)?)?;
            meta.history.push(rec);
        }
        if due(meta.iteration, args.checkpoint_every, iterations) {
            meta.rng = rng.state();
            meta.opt_g_steps = m.opt_g.steps();
            meta.opt_d_steps = m.opt_d.steps();
            meta.elapsed_s = clock.seconds();
            save_checkpoint(&run.checkpoint, &m, &meta)?;
            run.stop_if_asked(args, meta.iteration, &bar)?;
        }
    }
    let seconds = run.finish(&bar, &clock, iterations, 3)?;

    // The model file: generator tensors under their PyTorch names, and the manifest.
    let created_at = unix_now();
    let name = model_name(&args.out);
    let mut recipe = BTreeMap::new();
    for (k, v) in [
        ("g_lr", serde_json::json!(args.g_lr)),
        ("d_lr", serde_json::json!(args.d_lr)),
        ("clip_g", serde_json::json!(args.clip_g)),
        ("best_k", serde_json::json!(args.best_k)),
        ("l2_weight", serde_json::json!(args.l2_weight)),
        ("d_type", serde_json::json!("global")),
        ("d_steps", serde_json::json!(1)),
        ("g_steps", serde_json::json!(1)),
        ("final_state", serde_json::json!("last (as SGAN's g_state)")),
        ("val_history", serde_json::to_value(&meta.history)?),
    ] {
        recipe.insert(k.to_string(), v);
    }
    let mut manifest = Manifest {
        format_version: FORMAT_VERSION,
        name: name.clone(),
        version: format!("{}-s{}", created_at as u64, args.seed),
        architecture: arch,
        config: serde_json::to_value(&cfg)?,
        time_step: 0.4,
        obs_len: cfg.obs_len,
        pred_len: cfg.pred_len,
        qtc: settings,
        training: Some(TrainingInfo {
            data: if args.dataset == "all" {
                "eth_ucy: union of the five train splits; validated on the union of the val splits"
                    .into()
            } else {
                format!(
                    "eth_ucy/{} leave-one-out: train on the other four scenes' train splits",
                    args.dataset
                )
            },
            train_scenes,
            train_windows: train_s.len(),
            seed: args.seed,
            iterations,
            batch_size: args.batch_size,
            seconds,
            recipe,
        }),
        metrics: BTreeMap::new(),
        created_at,
        source_revision: crate::checkpoint::source_revision(),
    };
    let g_tensors: HashMap<String, Tensor> = tensors_with_prefix(&named_vars(&m.g_vars)?, "");
    // Final metrics through the same loader and predictor the server and `eval` use.
    let tmp_bytes = run.probe_model_file(&manifest, &g_tensors)?;
    let predictor = predictor_from_bytes(&name, &tmp_bytes)?;
    let mut metrics = BTreeMap::new();
    let wanted: Vec<&str> = args.final_eval.split(',').map(str::trim).collect();
    // The test split is sampled with the stream `neurosym-train eval --dataset <scene>` uses (one
    // per scene), so `eval --seed <seed>` on the written file reproduces the manifest's test numbers.
    let test_stream = args
        .dataset
        .parse::<EthUcyScene>()
        .map(|scene| scene as u64)
        .unwrap_or(0);
    for (split, windows, stream) in [("val", &val_w, 0), ("test", &test_w, test_stream)] {
        if wanted.contains(&split) && !windows.is_empty() {
            let s = evaluate_windows(
                predictor.as_ref(),
                windows,
                &wcfg,
                args.eval_samples,
                Protocol::Scene,
                args.seed,
                stream,
            )?;
            writeln!(run.log, "final {split}: {}", serde_json::to_string(&s)?)?;
            metrics.insert(split.to_string(), s);
        }
    }
    manifest.metrics = metrics.clone();
    write_model_file(&args.out, &manifest, &g_tensors)?;
    writeln!(run.log, "wrote {}", args.out.display())?;
    Ok(TrainOutcome {
        out: args.out.clone(),
        iterations,
        seconds,
        metrics,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn max_abs_diff(a: &Tensor, b: &Tensor) -> f32 {
        (a - b)
            .and_then(|d| d.abs())
            .and_then(|d| d.flatten_all())
            .and_then(|d| d.max(0))
            .and_then(|d| d.to_scalar::<f32>())
            .expect("difference")
    }

    /// Where every D logit is < 0, back-propagating the D loss gives exactly zero gradients: the
    /// premise of skipping D's backward (D becomes inert early in training, docs/training.md).
    #[test]
    fn inert_discriminator_has_exactly_zero_gradients() {
        let (b, cfg) = hotel_batch();
        let mut rng = Rng::new(5);
        let m = Models::new(&cfg, 1e-3, 1e-3, &mut rng).expect("models");
        // Make D inert the way training does: the classifier's last bias far below zero.
        let bias = named_vars(&m.d_vars)
            .expect("vars")
            .into_iter()
            .find(|(name, _)| name == "real_classifier.2.bias")
            .expect("last classifier bias")
            .1;
        bias.set(&Tensor::new(&[-100f32], &Device::Cpu).expect("bias"))
            .expect("set bias");
        let traj = Tensor::cat(&[&b.obs_traj, &b.pred_gt], 0).expect("traj");
        let traj_rel = Tensor::cat(&[&b.obs_rel, &b.pred_gt_rel], 0).expect("traj_rel");
        let logits =
            m.d.forward_logits(&traj, &traj_rel, &b.scenes)
                .expect("logits");
        assert!(all_negative(&logits).expect("max"), "D is not inert");
        let scores = m.d.forward(&traj, &traj_rel, &b.scenes).expect("scores");
        assert_eq!(
            scores
                .flatten_all()
                .and_then(|s| s.to_vec1::<f32>())
                .expect("scores"),
            vec![0.0; b.scenes.num_agents()]
        );
        let loss = discriminator_loss(&logits.relu().expect("relu"), &scores, 0.9).expect("loss");
        let grads = loss.backward().expect("backward");
        let mut seen = 0;
        let vars = named_vars(&m.d_vars).expect("vars");
        let total = vars.len();
        for (name, var) in vars {
            if let Some(g) = grads.get(var.as_tensor()) {
                let max = g.abs().and_then(|g| g.flatten_all()).and_then(|g| g.max(0));
                assert_eq!(
                    max.and_then(|m| m.to_scalar::<f32>()).expect("max"),
                    0.0,
                    "{name}"
                );
                seen += 1;
            }
        }
        // Every variable gets a (zero) gradient, so the real step decays every moment, as
        // Adam::step_with_zero_gradients does.
        assert_eq!(seen, total, "D variables without a gradient");
    }

    fn hotel_batch() -> (Batch, SganConfig) {
        let root = data_root(None);
        let windows = WindowSet::eth_ucy(
            &root,
            EthUcyScene::Hotel,
            Split::Val,
            WindowConfig::sgan(12),
        )
        .expect("hotel val split")
        .windows;
        let cfg = SganConfig::neurosym();
        let weighting = PairWeighting::new(&QtcSettings {
            config: QtcConfig::default(),
            alpha_mode: AlphaMode::Cnd,
            alpha_constant: None,
        })
        .expect("weighting");
        let samples = make_samples(windows, cfg.obs_len, Some(&weighting)).expect("samples");
        let picked: Vec<&Sample> = samples
            .iter()
            .step_by(samples.len() / 12)
            .take(12)
            .collect();
        let b = collate(&picked, cfg.obs_len, cfg.pred_len, &Device::Cpu).expect("batch");
        (b, cfg)
    }

    /// Decoding only the winners with gradients gives the loss and gradient of back-propagating
    /// through all k samples.
    #[test]
    fn winner_only_variety_gradient_equals_all_k() {
        let (b, cfg) = hotel_batch();
        let mut rng = Rng::new(3);
        let m = Models::new(&cfg, 1e-3, 1e-3, &mut rng).expect("models");
        let z = noise(&mut rng, 20, b.scenes.num_scenes(), cfg.noise_dim).expect("noise");
        let (l2_a, adv_a, _) = g_losses(&m, &b, &cfg, 1.0, &z, 0.9).expect("winner losses");
        let (l2_b, adv_b) = g_losses_all_k(&m, &b, &cfg, 1.0, &z, 0.9).expect("all-k losses");
        let (la, lb) = (
            l2_a.to_scalar::<f32>().expect("l2"),
            l2_b.to_scalar::<f32>().expect("l2"),
        );
        assert!((la - lb).abs() <= 1e-5 * lb.abs().max(1.0), "{la} vs {lb}");
        assert!(max_abs_diff(&adv_a, &adv_b) <= 1e-6);
        let ga = (&l2_a + &adv_a)
            .and_then(|l| l.backward())
            .expect("backward");
        let gb = (&l2_b + &adv_b)
            .and_then(|l| l.backward())
            .expect("backward");
        let mut compared = 0;
        for (name, var) in named_vars(&m.g_vars).expect("vars") {
            let (a, b) = (ga.get(var.as_tensor()), gb.get(var.as_tensor()));
            match (a, b) {
                (Some(a), Some(b)) => {
                    let scale = b.abs().and_then(|t| t.flatten_all()).and_then(|t| t.max(0));
                    let scale = scale.and_then(|t| t.to_scalar::<f32>()).expect("scale");
                    let diff = max_abs_diff(a, b);
                    assert!(
                        diff <= 1e-4 * scale.max(1e-3),
                        "{name}: {diff} (scale {scale})"
                    );
                    compared += 1;
                }
                (None, None) => {}
                _ => panic!("{name}: a gradient on one side only"),
            }
        }
        assert!(compared > 10, "only {compared} gradients compared");
    }
}
