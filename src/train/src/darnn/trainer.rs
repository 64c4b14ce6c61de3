//! [`DarnnTrainer`]: DA-RNN / NeuroSyM DA-RNN on the café scene (spec §8.5) as a [`Trainable`]:
//! MSE over (B, H, 2), two Adams (encoder `enc.*`, decoder `dec.*` variables) with
//! lr = lr0 · decay^⌊step / decay_every⌋ (staircase, per batch) and global-norm clipping per group,
//! batch 5 with the epoch's short last batch dropped, 80 epochs, TensorFlow's default init from the
//! run's seeded RNG. With `--targets displacement` (the default) the inputs and outputs are the
//! [`Encoding::Displacement`] fitted on the training windows and the output layer starts at 0 (an
//! untrained model forecasts its prior). The model file holds the last state (as the SGAN
//! family's), or with `--patience` the state of the best validation RMSE (early stopping).

use std::collections::HashMap;

use anyhow::{Context, Result, ensure};
use candle_core::{DType, Device, Tensor};
use candle_nn::{VarBuilder, VarMap};
use neurosym_core::cluster::{ClusterConfig, ClusterWindow};
use neurosym_core::dataset::data_root;
use neurosym_core::qtc::QtcConfig;
use neurosym_core::rng::Rng;
use neurosym_nets::darnn::encoding::predict_windows;
use neurosym_nets::darnn::init::{tf_init, zero_output_layer};
use neurosym_nets::darnn::{Darnn, DarnnBatch, DarnnConfig, DarnnPredictor, Encoding, Prior};
use neurosym_nets::loader::predictor_from_bytes;
use neurosym_nets::model_file::{Manifest, parse_model_file};
use neurosym_nets::optim::{Adam, AdamConfig};
use neurosym_nets::predictor::Architecture;
use serde::{Deserialize, Serialize};

use super::args::{DarnnArgs, DarnnLoss, DarnnPrior, DarnnTargets, SelectOn};
use super::{CafeData, DarnnMetrics, JRDB_CAFE, cafe_objects, load_cafe, metrics};
use crate::batch::Loader;
use crate::checkpoint::{named_vars, restore_vars, tensors_with_prefix};
use crate::learner::{FinalSplit, FinishedRun, Trainable};

mod manifest;

use manifest::summary;

/// Added under the square root of the ADE loss (network units²), so its gradient stays finite.
const ADE_EPS: f64 = 1e-6;

/// One validation record.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ValRecord {
    /// Iterations done.
    pub iteration: u64,
    /// The loader's epoch.
    pub epoch: u64,
    /// The last step's learning rate.
    pub lr: f64,
    /// The last step's training loss.
    pub train_loss: f64,
    /// Validation metrics.
    pub val: DarnnMetrics,
}

/// The losses of one step.
#[derive(Debug, Clone, Copy)]
pub struct StepLosses {
    /// The step's learning rate.
    pub lr: f64,
    /// The step's MSE.
    pub train_loss: f64,
}

/// DA-RNN's checkpoint metadata beside the loop's.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct DarnnMeta {
    opt_enc_steps: u64,
    opt_dec_steps: u64,
    /// Early stopping's state (its weights are the checkpoint's `best.` tensors).
    #[serde(default)]
    early: EarlyStop,
}

/// Early stopping: the best validation so far and the validations since.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
struct EarlyStop {
    /// Iteration and val metric (`--select-on`) of the best validation.
    best: Option<(u64, f64)>,
    /// Validations since the best one.
    stale: u64,
}

/// A DA-RNN run: arguments, café windows, network and optimisers.
pub struct DarnnTrainer {
    args: DarnnArgs,
    cfg: DarnnConfig,
    qtc: QtcConfig,
    data: CafeData,
    iterations: u64,
    per_epoch: u64,
    vm: VarMap,
    net: Darnn,
    opt_enc: Adam,
    opt_dec: Adam,
    early: EarlyStop,
    /// The weights of the best validation (with `--patience`).
    best: HashMap<String, Tensor>,
}

/// The encoding of a run: the paper's absolute coordinates, or displacements with the scales of
/// the training windows.
fn encoding(args: &DarnnArgs, train: &[ClusterWindow]) -> Result<Encoding> {
    Ok(match args.targets {
        DarnnTargets::Absolute => Encoding::Absolute,
        DarnnTargets::Displacement => Encoding::fit(
            train,
            match args.prior {
                DarnnPrior::Cv => Prior::Cv,
                DarnnPrior::Zero => Prior::Zero,
            },
        )?,
    })
}

/// The model configuration of a run, with its `encoding` (absolute, or displacements with the
/// scales of the training windows and a prior).
pub fn model_config(args: &DarnnArgs, encoding: Encoding) -> Result<DarnnConfig> {
    let cfg = DarnnConfig {
        n_star: args.n_star,
        obs_len: args.obs_len,
        pred_len: args.pred_len,
        enc_hidden: args.hidden,
        dec_hidden: args.hidden,
        input_attention: !args.no_input_attention,
        alpha_scaling: args.arch.architecture() == Architecture::NeurosymDarnn,
        radius: args.radius,
        static_objects: cafe_objects(),
        encoding,
    };
    cfg.validate()?;
    Ok(cfg)
}

/// A full batch: the loader's short last batch of an epoch is dropped (TF `drop_remainder`).
fn next_full_batch(loader: &mut Loader, rng: &mut Rng) -> Vec<usize> {
    loop {
        let idx = loader.next_batch(rng);
        if idx.len() == loader.batch_size || loader.order.len() < loader.batch_size {
            return idx;
        }
    }
}

fn check_args(args: &DarnnArgs) -> Result<()> {
    ensure!(
        args.dataset == JRDB_CAFE,
        "DA-RNN trains on --dataset {JRDB_CAFE}, not {:?}",
        args.dataset
    );
    ensure!(args.batch_size > 0, "--batch-size must be positive");
    ensure!(
        args.lr > 0.0 && args.lr_decay > 0.0 && args.clip >= 0.0,
        "--lr and --lr-decay must be > 0, --clip >= 0"
    );
    Ok(())
}

/// The café windows of a run, at most `--max-windows` per split.
fn load_data(args: &DarnnArgs, qtc: &QtcConfig) -> Result<CafeData> {
    let root = data_root(args.run.data_root.as_deref());
    let cluster = ClusterConfig {
        radius: args.radius,
        n_star: args.n_star,
    };
    let mut data = load_cafe(&root, cluster, qtc, args.obs_len, args.pred_len)?;
    if let Some(m) = args.run.max_windows {
        data.splits.train.truncate(m);
        data.splits.val.truncate(m);
        data.splits.test.truncate(m);
    }
    ensure!(
        !data.splits.train.is_empty() && !data.splits.val.is_empty(),
        "empty training or validation split"
    );
    Ok(data)
}

impl DarnnTrainer {
    /// Loads the café windows of `args` and builds the network with TF's init drawn from `rng` (the
    /// run's RNG, which then goes on to the training loop).
    pub fn new(args: &DarnnArgs, rng: &mut Rng) -> Result<Self> {
        check_args(args)?;
        let qtc = args.qtc.config()?;
        let data = load_data(args, &qtc)?;
        let cfg = model_config(args, encoding(args, &data.splits.train)?)?;
        let per_epoch = (data.splits.train.len() / args.batch_size).max(1) as u64;
        let iterations = args
            .run
            .iterations
            .unwrap_or((args.epochs * per_epoch as f64) as u64);
        ensure!(iterations > 0, "zero iterations");
        let vm = VarMap::new();
        let net = Darnn::new(&cfg, VarBuilder::from_varmap(&vm, DType::F32, &Device::Cpu))?;
        tf_init(&vm, rng)?;
        if cfg.encoding != Encoding::Absolute {
            zero_output_layer(&vm)?;
        }
        let adam = AdamConfig {
            lr: args.lr,
            ..AdamConfig::default()
        };
        let opt_enc = Adam::new(named_vars(&vm, "enc.")?, adam)?;
        let opt_dec = Adam::new(named_vars(&vm, "dec.")?, adam)?;
        Ok(Self {
            args: args.clone(),
            cfg,
            qtc,
            data,
            iterations,
            per_epoch,
            vm,
            net,
            opt_enc,
            opt_dec,
            early: EarlyStop::default(),
            best: HashMap::new(),
        })
    }

    /// Records a validation for early stopping (with `--patience`): a new best `--select-on`
    /// metric keeps a copy of the weights.
    fn track_best(&mut self, iteration: u64, val: &DarnnMetrics) -> Result<()> {
        if self.args.patience == 0 {
            return Ok(());
        }
        let score = match self.args.select_on {
            SelectOn::Rmse => val.rmse,
            SelectOn::Ade => val.ade,
        };
        if self.early.best.is_none_or(|(_, b)| score < b) {
            self.early = EarlyStop {
                best: Some((iteration, score)),
                stale: 0,
            };
            self.best = named_vars(&self.vm, "")?
                .iter()
                .map(|(k, v)| Ok((k.clone(), v.as_tensor().copy()?)))
                .collect::<Result<_>>()?;
        } else {
            self.early.stale += 1;
        }
        Ok(())
    }

    /// What the model file holds, for the recipe.
    fn final_state(&self) -> String {
        match self.early.best {
            Some((it, score)) if self.args.patience > 0 => format!(
                "best val {} {score:.4} at iteration {it} (patience {} validations)",
                match self.args.select_on {
                    SelectOn::Rmse => "RMSE",
                    SelectOn::Ade => "ADE",
                },
                self.args.patience
            ),
            _ => "last".into(),
        }
    }

    /// The staircase learning rate of iteration `iteration`.
    fn lr_at(&self, iteration: u64) -> f64 {
        let k = (iteration / self.args.decay_every.max(1)) as i32;
        self.args.lr * self.args.lr_decay.powi(k)
    }
}

impl Trainable for DarnnTrainer {
    const CHECKPOINT_KEY: &'static str = "neurosym.darnn-checkpoint";
    type Losses = StepLosses;
    type Record = ValRecord;
    type Meta = DarnnMeta;

    /// Every argument but the output paths (which DA-RNN checkpoints have never compared).
    fn run_args(&self) -> Result<serde_json::Value> {
        let mut v = serde_json::to_value(&self.args)?;
        if let Some(map) = v.as_object_mut() {
            map.remove("out");
            map.remove("run_dir");
        }
        Ok(v)
    }

    fn iterations(&self) -> u64 {
        self.iterations
    }

    fn loader(&self) -> Loader {
        Loader::new(self.data.splits.train.len(), self.args.batch_size)
    }

    fn describe(&self) -> String {
        let s = &self.data.splits;
        format!(
            "{} centres; {} windows train, {} val, {} test; {} iterations ({} per epoch)",
            self.data.centres,
            s.train.len(),
            s.val.len(),
            s.test.len(),
            self.iterations,
            self.per_epoch
        )
    }

    fn step(&mut self, iteration: u64, loader: &mut Loader, rng: &mut Rng) -> Result<StepLosses> {
        let lr = self.lr_at(iteration);
        self.opt_enc.set_lr(lr);
        self.opt_dec.set_lr(lr);
        let idx = next_full_batch(loader, rng);
        let windows: Vec<&ClusterWindow> =
            idx.iter().map(|&i| &self.data.splits.train[i]).collect();
        let b = DarnnBatch::from_windows(&windows, &self.cfg, &Device::Cpu)?;
        let target = b
            .target
            .clone()
            .context("training windows without targets")?;
        // (B, H, 2) -> MSE
        let pred = self.net.forward(&b, self.cfg.pred_len)?.pred;
        let sq = (pred - target)?.sqr()?;
        let loss = match self.args.loss {
            DarnnLoss::Mse => sq.mean_all()?,
            // (B, H, 2) -> (B, H) distances -> mean
            DarnnLoss::Ade => (sq.sum(2)? + ADE_EPS)?.sqrt()?.mean_all()?,
        };
        let train_loss = loss.to_scalar::<f32>()? as f64;
        ensure!(
            train_loss.is_finite(),
            "loss diverged at iteration {}",
            iteration + 1
        );
        let grads = loss.backward()?;
        let clip = (self.args.clip > 0.0).then_some(self.args.clip);
        self.opt_enc.step(&grads, clip)?;
        self.opt_dec.step(&grads, clip)?;
        Ok(StepLosses { lr, train_loss })
    }

    fn validate(&mut self, iteration: u64, epoch: u64, last: &StepLosses) -> Result<ValRecord> {
        let h = self.cfg.pred_len;
        let val: Vec<&ClusterWindow> = self.data.splits.val.iter().collect();
        let val = metrics(&predict_windows(&self.net, &val, h, &Device::Cpu)?, &val, h)?;
        self.track_best(iteration, &val)?;
        Ok(ValRecord {
            iteration,
            epoch,
            lr: last.lr,
            train_loss: last.train_loss,
            val,
        })
    }

    fn stop_early(&self) -> bool {
        self.args.patience > 0 && self.early.stale >= self.args.patience
    }

    fn progress_message(record: &ValRecord) -> String {
        format!("val RMSE {:.3} ADE {:.3}", record.val.rmse, record.val.ade)
    }

    fn state(&mut self) -> Result<(HashMap<String, Tensor>, DarnnMeta)> {
        let mut all = tensors_with_prefix(&named_vars(&self.vm, "")?, "var.");
        all.extend(self.opt_enc.state_tensors("opt_enc."));
        all.extend(self.opt_dec.state_tensors("opt_dec."));
        all.extend(
            self.best
                .iter()
                .map(|(k, v)| (format!("best.{k}"), v.clone())),
        );
        let meta = DarnnMeta {
            opt_enc_steps: self.opt_enc.steps(),
            opt_dec_steps: self.opt_dec.steps(),
            early: self.early.clone(),
        };
        Ok((all, meta))
    }

    fn restore(&mut self, tensors: &HashMap<String, Tensor>, meta: &DarnnMeta) -> Result<()> {
        restore_vars(tensors, "var.", named_vars(&self.vm, "")?)?;
        self.opt_enc
            .load_state("opt_enc.", tensors, meta.opt_enc_steps)?;
        self.opt_dec
            .load_state("opt_dec.", tensors, meta.opt_dec_steps)?;
        self.early = meta.early.clone();
        self.best = tensors
            .iter()
            .filter_map(|(k, v)| Some((k.strip_prefix("best.")?.to_string(), v.clone())))
            .collect();
        Ok(())
    }

    fn model_file(
        &mut self,
        run: &FinishedRun<'_, ValRecord>,
    ) -> Result<(Manifest, HashMap<String, Tensor>)> {
        let manifest = self.manifest(run)?;
        let tensors = if self.args.patience > 0 && !self.best.is_empty() {
            self.best.clone()
        } else {
            tensors_with_prefix(&named_vars(&self.vm, "")?, "")
        };
        Ok((manifest, tensors))
    }

    /// Through the model file: loaded back (with the warm-up check) and evaluated by the loaded
    /// predictor's network; the split's metrics also go into the recipe as `final_<split>`.
    fn evaluate_final(
        &self,
        bytes: &[u8],
        manifest: &Manifest,
        split: &str,
    ) -> Result<Option<FinalSplit>> {
        let splits = &self.data.splits;
        let windows = if split == "val" {
            &splits.val
        } else {
            &splits.test
        };
        if windows.is_empty() {
            return Ok(None);
        }
        predictor_from_bytes(&manifest.name, bytes)?;
        let file = parse_model_file(bytes)?;
        let loaded = DarnnPredictor::from_manifest(&manifest.name, &file.manifest, file.tensors)?;
        let h = self.cfg.pred_len;
        let refs: Vec<&ClusterWindow> = windows.iter().collect();
        let m = metrics(&loaded.predict_windows(&refs, h)?, &refs, h)?;
        Ok(Some(FinalSplit {
            line: serde_json::to_string(&m)?,
            summary: summary(&m),
            in_recipe: true,
        }))
    }
}
