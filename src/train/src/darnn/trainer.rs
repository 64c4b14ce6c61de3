//! The DA-RNN training loop (spec §8.5): MSE over (B, H, 2), two Adams (encoder `enc.*`, decoder
//! `dec.*` variables) with lr = lr0 · decay^⌊step / decay_every⌋ (staircase, per batch) and
//! global-norm clipping per group, batch 5 with the epoch's short last batch dropped, 80 epochs,
//! TensorFlow's default init from the run's seeded RNG.
//!
//! A checkpoint holds both variable groups, both Adam states, the RNG state, the loader's
//! permutation and position, the iteration, the validation history and the wall time; a run
//! stopped at any moment and restarted with `--resume` ends with the same model file tensors as an
//! uninterrupted run (single-threaded CPU). The final model is the last state (as the SGAN trainer).

use std::collections::{BTreeMap, HashMap};
use std::io::Write;
use std::path::Path;

use anyhow::{Context, Result, ensure};
use candle_core::{DType, Device, Tensor};
use candle_nn::{VarBuilder, VarMap};
use neurosym_core::cluster::{ClusterConfig, ClusterWindow};
use neurosym_core::dataset::data_root;
use neurosym_core::metrics::MetricSummary;
use neurosym_core::rng::Rng;
use neurosym_nets::darnn::init::tf_init;
use neurosym_nets::darnn::{Darnn, DarnnBatch, DarnnConfig, DarnnPredictor};
use neurosym_nets::loader::predictor_from_bytes;
use neurosym_nets::model_file::{
    AlphaMode, FORMAT_VERSION, Manifest, QtcSettings, TrainingInfo, parse_model_file, unix_now,
    write_model_file,
};
use neurosym_nets::optim::{Adam, AdamConfig};
use neurosym_nets::predictor::Architecture;
use serde::{Deserialize, Serialize};

use super::{DarnnMetrics, JRDB_CAFE, cafe_objects, load_cafe, metrics};
use crate::batch::Loader;
use crate::checkpoint::{
    self, RunFiles, WallClock, due, model_name, named_vars, progress_bar, tensors_with_prefix,
};
use crate::trainer::{TrainArgs, TrainOutcome, qtc_config};

const CHECKPOINT_KEY: &str = "neurosym.darnn-checkpoint";

/// Windows per forward when evaluating.
const EVAL_CHUNK: usize = 512;

#[derive(Debug, Clone, Serialize, Deserialize)]
struct ValRecord {
    iteration: u64,
    epoch: u64,
    lr: f64,
    train_loss: f64,
    val: DarnnMetrics,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
struct CheckpointMeta {
    args: serde_json::Value,
    iteration: u64,
    rng: [u64; 4],
    loader: Loader,
    opt_enc_steps: u64,
    opt_dec_steps: u64,
    history: Vec<ValRecord>,
    elapsed_s: f64,
}

/// Whether `--arch` names a DA-RNN architecture.
pub fn is_darnn_arch(arch: &str) -> bool {
    matches!(arch, "darnn" | "neurosym-darnn")
}

/// The model configuration of a run.
pub fn model_config(args: &TrainArgs) -> Result<DarnnConfig> {
    let arch: Architecture = args.arch.parse()?;
    let cfg = DarnnConfig {
        n_star: args.darnn_n_star,
        obs_len: args.darnn_obs_len,
        pred_len: args.pred_len,
        enc_hidden: args.darnn_hidden,
        dec_hidden: args.darnn_hidden,
        input_attention: !args.darnn_no_input_attention,
        alpha_scaling: arch == Architecture::NeurosymDarnn,
        radius: args.darnn_radius,
        static_objects: cafe_objects(),
    };
    cfg.validate()?;
    Ok(cfg)
}

/// The arguments that define a run (checked on resume).
fn run_args(args: &TrainArgs) -> serde_json::Value {
    serde_json::json!({
        "arch": args.arch, "dataset": args.dataset, "pred_len": args.pred_len, "seed": args.seed,
        "iterations": args.iterations, "qtc_calculus": args.qtc_calculus,
        "qtc_threshold": args.qtc_threshold, "cnd_rule": args.cnd_rule, "q12": args.q12,
        "val_every": args.val_every, "checkpoint_every": args.checkpoint_every,
        "max_windows": args.max_windows, "final_eval": args.final_eval,
        "batch_size": args.darnn_batch_size, "epochs": args.darnn_epochs, "lr": args.darnn_lr,
        "lr_decay": args.darnn_lr_decay, "decay_every": args.darnn_decay_every,
        "clip": args.darnn_clip, "hidden": args.darnn_hidden,
        "no_input_attention": args.darnn_no_input_attention, "radius": args.darnn_radius,
        "n_star": args.darnn_n_star, "obs_len": args.darnn_obs_len,
    })
}

/// Predictions of `net` for `windows`, (windows, H, 2) row-major.
pub fn predict(net: &Darnn, windows: &[&ClusterWindow], h: usize) -> Result<Vec<f32>> {
    let mut out = Vec::with_capacity(windows.len() * h * 2);
    for chunk in windows.chunks(EVAL_CHUNK) {
        let b = DarnnBatch::from_windows(chunk, net.config(), &Device::Cpu)?;
        out.extend(net.forward(&b, h)?.pred.flatten_all()?.to_vec1::<f32>()?);
    }
    Ok(out)
}

fn lr_at(args: &TrainArgs, iteration: u64) -> f64 {
    let k = (iteration / args.darnn_decay_every.max(1)) as i32;
    args.darnn_lr * args.darnn_lr_decay.powi(k)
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

fn save_checkpoint(
    path: &Path,
    vm: &VarMap,
    opts: [&Adam; 2],
    meta: &CheckpointMeta,
) -> Result<()> {
    let mut all = tensors_with_prefix(&named_vars(vm, "")?, "var.");
    all.extend(opts[0].state_tensors("opt_enc."));
    all.extend(opts[1].state_tensors("opt_dec."));
    checkpoint::write_checkpoint(path, CHECKPOINT_KEY, &all, meta)
}

fn load_checkpoint(
    path: &Path,
    vm: &VarMap,
    opt_enc: &mut Adam,
    opt_dec: &mut Adam,
) -> Result<CheckpointMeta> {
    let (meta, tensors): (CheckpointMeta, _) = checkpoint::read_checkpoint(path, CHECKPOINT_KEY)?;
    checkpoint::restore_vars(&tensors, "var.", named_vars(vm, "")?)?;
    opt_enc.load_state("opt_enc.", &tensors, meta.opt_enc_steps)?;
    opt_dec.load_state("opt_dec.", &tensors, meta.opt_dec_steps)?;
    Ok(meta)
}

fn summary(m: &DarnnMetrics) -> MetricSummary {
    MetricSummary {
        ade: m.ade,
        fde: m.fde,
        de_std: 0.0,
        fde_std: 0.0,
        n_windows: m.n_windows,
        n_agents: m.n_windows,
    }
}

/// Runs (or resumes) a DA-RNN training run on the café scene and writes the model file.
pub fn train(args: &TrainArgs) -> Result<TrainOutcome> {
    ensure!(
        is_darnn_arch(&args.arch),
        "--arch {:?} is not a DA-RNN",
        args.arch
    );
    ensure!(
        args.dataset == JRDB_CAFE,
        "--arch {} trains on --dataset {JRDB_CAFE}, not {:?}",
        args.arch,
        args.dataset
    );
    ensure!(
        args.darnn_batch_size > 0 && args.val_every > 0 && args.checkpoint_every > 0,
        "--darnn-batch-size, --val-every and --checkpoint-every must be positive"
    );
    ensure!(
        args.darnn_lr > 0.0 && args.darnn_lr_decay > 0.0 && args.darnn_clip >= 0.0,
        "--darnn-lr and --darnn-lr-decay must be > 0, --darnn-clip >= 0"
    );
    let arch: Architecture = args.arch.parse()?;
    let cfg = model_config(args)?;
    let qtc = qtc_config(args)?;
    let (t, h) = (cfg.obs_len, cfg.pred_len);
    let root = data_root(args.data_root.as_deref());
    let data = load_cafe(
        &root,
        ClusterConfig {
            radius: cfg.radius,
            n_star: cfg.n_star,
        },
        &qtc,
        t,
        h,
    )?;
    let mut splits = data.splits;
    if let Some(m) = args.max_windows {
        splits.train.truncate(m);
        splits.val.truncate(m);
        splits.test.truncate(m);
    }
    ensure!(
        !splits.train.is_empty() && !splits.val.is_empty(),
        "empty training or validation split"
    );

    let mut run = RunFiles::open(args)?;
    let args_json = run_args(args);

    let batch_size = args.darnn_batch_size;
    let per_epoch = (splits.train.len() / batch_size).max(1) as u64;
    let iterations = args
        .iterations
        .unwrap_or((args.darnn_epochs * per_epoch as f64) as u64);
    ensure!(iterations > 0, "zero iterations");

    // Model, TF init from the run RNG, one optimiser per group.
    let dev = Device::Cpu;
    let mut rng = Rng::new(args.seed);
    let vm = VarMap::new();
    let net = Darnn::new(&cfg, VarBuilder::from_varmap(&vm, DType::F32, &dev))?;
    tf_init(&vm, &mut rng)?;
    let adam = AdamConfig {
        lr: args.darnn_lr,
        ..AdamConfig::default()
    };
    let mut opt_enc = Adam::new(named_vars(&vm, "enc.")?, adam)?;
    let mut opt_dec = Adam::new(named_vars(&vm, "dec.")?, adam)?;
    let mut meta = CheckpointMeta {
        args: args_json.clone(),
        iteration: 0,
        rng: rng.state(),
        loader: Loader::new(splits.train.len(), batch_size),
        opt_enc_steps: 0,
        opt_dec_steps: 0,
        history: Vec::new(),
        elapsed_s: 0.0,
    };
    if run.resuming(args)? {
        let saved = load_checkpoint(&run.checkpoint, &vm, &mut opt_enc, &mut opt_dec)?;
        run.ensure_same_args(&saved.args, &args_json)?;
        rng = Rng::from_state(saved.rng);
        meta = saved;
        writeln!(run.log, "resumed at iteration {}", meta.iteration)?;
    } else {
        writeln!(
            run.log,
            "start: {} centres; {} windows train, {} val, {} test; {iterations} iterations ({per_epoch} per epoch); args {}",
            data.centres,
            splits.train.len(),
            splits.val.len(),
            splits.test.len(),
            args_json
        )?;
    }

    let bar = progress_bar(args, iterations, meta.iteration);
    let clock = WallClock::start(meta.elapsed_s);
    let val_refs: Vec<&ClusterWindow> = splits.val.iter().collect();
    let clip = (args.darnn_clip > 0.0).then_some(args.darnn_clip);
    while meta.iteration < iterations {
        let lr = lr_at(args, meta.iteration);
        opt_enc.set_lr(lr);
        opt_dec.set_lr(lr);
        let idx = next_full_batch(&mut meta.loader, &mut rng);
        let windows: Vec<&ClusterWindow> = idx.iter().map(|&i| &splits.train[i]).collect();
        let b = DarnnBatch::from_windows(&windows, &cfg, &dev)?;
        let target = b
            .target
            .clone()
            .context("training windows without targets")?;
        // (B, H, 2) -> MSE
        let pred = net.forward(&b, h)?.pred;
        let loss = (pred - target)?.sqr()?.mean_all()?;
        let train_loss = loss.to_scalar::<f32>()? as f64;
        ensure!(
            train_loss.is_finite(),
            "loss diverged at iteration {}",
            meta.iteration + 1
        );
        let grads = loss.backward()?;
        opt_enc.step(&grads, clip)?;
        opt_dec.step(&grads, clip)?;
        meta.iteration += 1;
        bar.inc(1);
        if due(meta.iteration, args.val_every, iterations) {
            let val = metrics(&predict(&net, &val_refs, h)?, &val_refs, h)?;
            let rec = ValRecord {
                iteration: meta.iteration,
                epoch: meta.loader.epoch,
                lr,
                train_loss,
                val,
            };
            bar.set_message(format!("val RMSE {:.3} ADE {:.3}", val.rmse, val.ade));
            writeln!(run.log, "{}", serde_json::to_string(&rec)?)?;
            meta.history.push(rec);
        }
        if due(meta.iteration, args.checkpoint_every, iterations) {
            meta.rng = rng.state();
            meta.opt_enc_steps = opt_enc.steps();
            meta.opt_dec_steps = opt_dec.steps();
            meta.elapsed_s = clock.seconds();
            save_checkpoint(&run.checkpoint, &vm, [&opt_enc, &opt_dec], &meta)?;
            run.stop_if_asked(args, meta.iteration, &bar)?;
        }
    }
    let seconds = run.finish(&bar, &clock, iterations, 4)?;

    // The model file.
    let created_at = unix_now();
    let name = model_name(&args.out);
    let settings = (arch == Architecture::NeurosymDarnn).then_some(QtcSettings {
        config: qtc,
        alpha_mode: AlphaMode::Cnd,
        alpha_constant: None,
    });
    let mut recipe = BTreeMap::new();
    for (k, v) in [
        ("batch_size", serde_json::json!(batch_size)),
        ("epochs", serde_json::json!(args.darnn_epochs)),
        ("lr", serde_json::json!(args.darnn_lr)),
        ("lr_decay", serde_json::json!(args.darnn_lr_decay)),
        ("decay_every", serde_json::json!(args.darnn_decay_every)),
        ("clip_per_group", serde_json::json!(args.darnn_clip)),
        (
            "optimiser",
            serde_json::json!("two Adams (enc., dec.), torch semantics, no weight decay"),
        ),
        ("loss", serde_json::json!("MSE over (B, H, 2)")),
        (
            "init",
            serde_json::json!("TF defaults: Glorot-uniform kernels, zero biases, forget bias 1"),
        ),
        (
            "split",
            serde_json::json!(
                "chronological per cluster: first 80 % train, next 10 % val, last 10 % test"
            ),
        ),
        ("final_state", serde_json::json!("last")),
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
        time_step: neurosym_core::dataset::jrdb::JRDB_TIME_STEP,
        obs_len: t,
        pred_len: h,
        qtc: settings,
        training: Some(TrainingInfo {
            data: format!(
                "jrdb/bytes-cafe-2019-02-07_0 (2.5 Hz), {} centres, clusters radius {} m, n* {}, café objects",
                data.centres, cfg.radius, cfg.n_star
            ),
            train_scenes: vec![JRDB_CAFE.to_string()],
            train_windows: splits.train.len(),
            seed: args.seed,
            iterations,
            batch_size,
            seconds,
            recipe,
        }),
        metrics: BTreeMap::new(),
        created_at,
        source_revision: crate::checkpoint::source_revision(),
    };
    let tensors: HashMap<String, Tensor> = tensors_with_prefix(&named_vars(&vm, "")?, "");
    // Final metrics through the model file: written, loaded back (with the warm-up check), and
    // evaluated by the loaded predictor's network.
    let bytes = run.probe_model_file(&manifest, &tensors)?;
    predictor_from_bytes(&name, &bytes)?;
    let file = parse_model_file(&bytes)?;
    let loaded = DarnnPredictor::from_manifest(&name, &file.manifest, file.tensors)?;
    let mut out_metrics = BTreeMap::new();
    let wanted: Vec<&str> = args.final_eval.split(',').map(str::trim).collect();
    for (split, windows) in [("val", &splits.val), ("test", &splits.test)] {
        if wanted.contains(&split) && !windows.is_empty() {
            let refs: Vec<&ClusterWindow> = windows.iter().collect();
            let m = metrics(&loaded.predict_windows(&refs, h)?, &refs, h)?;
            writeln!(run.log, "final {split}: {}", serde_json::to_string(&m)?)?;
            if let Some(tr) = manifest.training.as_mut() {
                tr.recipe
                    .insert(format!("final_{split}"), serde_json::to_value(m)?);
            }
            out_metrics.insert(split.to_string(), summary(&m));
        }
    }
    manifest.metrics = out_metrics.clone();
    write_model_file(&args.out, &manifest, &tensors)?;
    writeln!(run.log, "wrote {}", args.out.display())?;
    Ok(TrainOutcome {
        out: args.out.clone(),
        iterations,
        seconds,
        metrics: out_metrics,
    })
}
