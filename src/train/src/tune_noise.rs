//! `neurosym-train tune-noise`: chooses an SGAN-family model's sampling temperature, the σ of its
//! noise z (`SganConfig::noise_std`, 1 in training), on the **val** split, and writes a copy of the
//! model file that samples with it.
//!
//! Every candidate σ is scored as the trainer's validation scores a generator: best of
//! `--samples`, scene protocol, through the serving predictor, on the val windows of the model's
//! `--dataset` (the other four scenes' val files for a held-out scene, the union of the val splits
//! for `all`; plus the JRDB café's val windows when the model was trained with them, as the
//! trainer validated it), seed `--seed`. The lowest val ADE wins (ties: the first candidate, so
//! list 1 first); the test split is never read for the choice. The written file's manifest holds the
//! chosen σ in its config, every candidate's val ADE/FDE under `training.recipe.noise_std_tuning`,
//! and its metrics measured again with the chosen σ (val, and test for a held-out scene) exactly as
//! the trainer measures them, so `eval --seed <training seed>` reproduces its test numbers.

use std::path::PathBuf;

use anyhow::{Context, Result, ensure};
use clap::Args;
use serde::Serialize;

use neurosym_core::dataset::{EthUcyScene, data_root};
use neurosym_core::metrics::{MetricSummary, Protocol};
use neurosym_core::window::{SceneWindow, WindowConfig};
use neurosym_nets::loader::predictor_from_bytes;
use neurosym_nets::model_file::{
    Manifest, ModelFile, model_file_bytes, read_model_file, write_atomically,
};
use neurosym_nets::predictor::Architecture;
use neurosym_nets::sgan::config::NoiseDraws;

use crate::evaluate::evaluate_windows;
use crate::sgan::data::{add_cafe_val, dataset_splits};

/// Arguments of `neurosym-train tune-noise`.
#[derive(Debug, Args)]
pub struct TuneNoiseArgs {
    /// The model file to tune (SGAN family).
    #[arg(long)]
    pub model: PathBuf,
    /// What the model was trained for: its held-out scene, or `all`.
    #[arg(long)]
    pub dataset: String,
    /// Candidate σ of z.
    #[arg(long, value_delimiter = ',', default_value = "1,0.5,0.75,1.25,1.5,2")]
    pub candidates: Vec<f32>,
    /// How the copy draws its noise: `iid` (as trained) or `sobol` (a scrambled quasi-Monte
    /// Carlo set, `SganConfig::noise_draws`); every candidate is scored with it.
    #[arg(long, value_enum, default_value_t = NoiseDraws::Iid)]
    pub draws: NoiseDraws,
    /// Samples K for best-of-K.
    #[arg(long, default_value_t = 20)]
    pub samples: usize,
    /// Seed of the val sampling (the trainer's validation uses the run seed).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Where to write the tuned model file.
    #[arg(long)]
    pub out: PathBuf,
    /// Data root (holds eth_ucy/); defaults to $NEUROSYM_DATA or the checkout's data/.
    #[arg(long, env = "NEUROSYM_DATA")]
    pub data_root: Option<PathBuf>,
}

/// One candidate's val score.
#[derive(Debug, Clone, Copy, Serialize)]
struct Candidate {
    noise_std: f32,
    val_ade: f64,
    val_fde: f64,
}

/// Whether the model's training read the café's windows (`--cafe-repeat`): then its validation
/// read the café's val windows too.
fn trained_with_cafe(manifest: &Manifest) -> bool {
    manifest
        .training
        .as_ref()
        .is_some_and(|t| t.train_scenes.iter().any(|s| s == "cafe"))
}

/// `file` sampling with σ `std` drawn as `draws`: its manifest with `config.noise_std` and
/// `config.noise_draws` set (the latter left out for `iid`, as the trainer writes it), as
/// model-file bytes.
fn with_noise_std(file: &ModelFile, std: f32, draws: NoiseDraws) -> Result<(Manifest, Vec<u8>)> {
    let mut manifest = file.manifest.clone();
    let config = manifest
        .config
        .as_object_mut()
        .context("the manifest's config is not an object")?;
    config.insert("noise_std".into(), serde_json::json!(std));
    config.remove("noise_draws");
    if !draws.is_iid() {
        config.insert("noise_draws".into(), serde_json::to_value(draws)?);
    }
    let bytes = model_file_bytes(&manifest, &file.tensors)?;
    Ok((manifest, bytes))
}

/// Best-of-K, scene protocol, of `bytes` on `windows`.
fn score(
    bytes: &[u8],
    windows: &[SceneWindow],
    pred_len: usize,
    args: &TuneNoiseArgs,
    seed: u64,
    stream: u64,
) -> Result<MetricSummary> {
    let predictor = predictor_from_bytes("tune-noise", bytes)?;
    evaluate_windows(
        predictor.as_ref(),
        windows,
        &WindowConfig::sgan(pred_len),
        args.samples,
        Protocol::Scene,
        seed,
        stream,
    )
}

/// Runs the search and writes the tuned file.
pub fn run(args: &TuneNoiseArgs) -> Result<()> {
    ensure!(!args.candidates.is_empty(), "--candidates is empty");
    ensure!(
        args.candidates.iter().all(|c| c.is_finite() && *c > 0.0),
        "every candidate must be finite and > 0"
    );
    let file = read_model_file(&args.model)
        .with_context(|| format!("reading {}", args.model.display()))?;
    ensure!(
        matches!(
            file.manifest.architecture,
            Architecture::Sgan | Architecture::NeurosymSgan | Architecture::NeurosymSganConst
        ),
        "tune-noise tunes SGAN-family models, not {}",
        file.manifest.architecture
    );
    let pred_len = file.manifest.pred_len;
    let root = data_root(args.data_root.as_deref());
    let wcfg = WindowConfig::sgan(pred_len);
    let mut splits = dataset_splits(&root, &args.dataset, wcfg)?;
    if trained_with_cafe(&file.manifest) {
        add_cafe_val(&mut splits, &root, &wcfg)?;
    }
    let mut tried = Vec::new();
    for &std in &args.candidates {
        let (_, bytes) = with_noise_std(&file, std, args.draws)?;
        let s = score(&bytes, &splits.val, pred_len, args, args.seed, 0)?;
        eprintln!("noise_std {std}: val ADE {:.4} FDE {:.4}", s.ade, s.fde);
        tried.push(Candidate {
            noise_std: std,
            val_ade: s.ade,
            val_fde: s.fde,
        });
    }
    let best = tried
        .iter()
        .fold(tried[0], |b, c| if c.val_ade < b.val_ade { *c } else { b });
    write_tuned(&file, best, &tried, &splits, args)?;
    println!("{}", serde_json::to_string(&best)?);
    Ok(())
}

/// The version of a copy sampling with σ and `draws`: `<version>-noise<σ>[-sobol]`, where a
/// version that already ends so (a tuned file tuned again) has that ending replaced.
fn tuned_version(version: &str, sigma: f32, draws: NoiseDraws) -> String {
    let plain = version.strip_suffix("-sobol").unwrap_or(version);
    let base = match plain.rsplit_once("-noise") {
        Some((base, s)) if s.parse::<f32>().is_ok() => base,
        _ => plain,
    };
    let sobol = if draws.is_iid() { "" } else { "-sobol" };
    format!("{base}-noise{sigma}{sobol}")
}

/// Writes `file` with `best`'s σ, the search in its recipe and its metrics measured again.
fn write_tuned(
    file: &ModelFile,
    best: Candidate,
    tried: &[Candidate],
    splits: &crate::sgan::data::Splits,
    args: &TuneNoiseArgs,
) -> Result<()> {
    let (mut manifest, bytes) = with_noise_std(file, best.noise_std, args.draws)?;
    manifest.version = tuned_version(&manifest.version, best.noise_std, args.draws);
    let seed = manifest.training.as_ref().map_or(0, |t| t.seed);
    let test_stream = args
        .dataset
        .parse::<EthUcyScene>()
        .map_or(0, |scene| scene as u64);
    manifest.metrics.clear();
    for (split, windows, stream) in [("val", &splits.val, 0), ("test", &splits.test, test_stream)] {
        if !windows.is_empty() {
            let s = score(&bytes, windows, manifest.pred_len, args, seed, stream)?;
            manifest.metrics.insert(split.to_string(), s);
        }
    }
    if let Some(training) = manifest.training.as_mut() {
        training.recipe.insert(
            "noise_std_tuning".into(),
            serde_json::json!({
                "split": "val",
                "samples": args.samples,
                "seed": args.seed,
                "criterion": "lowest best-of-K val ADE, scene protocol",
                "draws": args.draws,
                "candidates": tried,
                "chosen": best.noise_std,
            }),
        );
    }
    let out = model_file_bytes(&manifest, &file.tensors)?;
    write_atomically(&args.out, &out)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use neurosym_nets::predictor::{PredictJob, PredictOptions, Prediction, PreparedScene};

    /// The forecast of a 2-agent scene by model-file `bytes`, K = 4.
    fn forecast(bytes: &[u8]) -> Result<Prediction> {
        let positions = (0..8)
            .flat_map(|t| [[0.4 * t as f64, 0.0], [5.0, 0.3 * t as f64]])
            .collect();
        let scene = PreparedScene {
            obs_len: 8,
            num_agents: 2,
            positions,
            static_objects: Vec::new(),
        };
        let job = PredictJob {
            scene: &scene,
            options: PredictOptions {
                samples: 4,
                horizon: 12,
                seed: 3,
            },
        };
        let p = predictor_from_bytes("t", bytes)?;
        Ok(p.predict_batch(std::slice::from_ref(&job))?.remove(0))
    }

    #[test]
    fn the_noise_std_is_written_into_the_config_and_changes_the_samples() -> Result<()> {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../models/results/recipe/zara1_12_neurosym-sgan_s0.safetensors");
        let file = read_model_file(&path)?;
        let original = forecast(&std::fs::read(&path)?)?;
        let (m1, unit) = with_noise_std(&file, 1.0, NoiseDraws::Iid)?;
        assert_eq!(m1.config["noise_std"], 1.0);
        assert!(m1.config.get("noise_draws").is_none());
        assert_eq!(forecast(&unit)?, original, "σ = 1 is the file as trained");
        let (m0, cold) = with_noise_std(&file, 0.25, NoiseDraws::Iid)?;
        assert_eq!(m0.config["noise_std"], 0.25);
        assert_ne!(forecast(&cold)?, original, "another σ gives other samples");
        Ok(())
    }

    #[test]
    fn a_tuned_copy_of_a_tuned_file_replaces_its_version_suffix() {
        let v = |version, sigma, draws| tuned_version(version, sigma, draws);
        assert_eq!(v("17-s0", 0.75, NoiseDraws::Iid), "17-s0-noise0.75");
        assert_eq!(
            v("17-s0-noise0.85", 0.75, NoiseDraws::Iid),
            "17-s0-noise0.75"
        );
        assert_eq!(
            v("17-s0-noise0.85-sobol", 0.6, NoiseDraws::Sobol),
            "17-s0-noise0.6-sobol"
        );
        assert_eq!(
            v("17-s0-noise0.6-sobol", 1.0, NoiseDraws::Iid),
            "17-s0-noise1"
        );
        assert_eq!(v("17-noisy", 1.0, NoiseDraws::Iid), "17-noisy-noise1");
    }

    #[test]
    fn cafe_trained_models_are_tuned_on_the_cafe_val_too() -> Result<()> {
        let models = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models");
        let shipped = read_model_file(&models.join("default.safetensors"))?;
        assert!(trained_with_cafe(&shipped.manifest));
        let eth_ucy =
            read_model_file(&models.join("results/recipe/zara1_12_neurosym-sgan_s0.safetensors"))?;
        assert!(!trained_with_cafe(&eth_ucy.manifest));
        Ok(())
    }

    #[test]
    fn sobol_draws_are_written_into_the_config_and_change_the_samples() -> Result<()> {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../models/results/recipe/zara1_12_neurosym-sgan_s0.safetensors");
        let file = read_model_file(&path)?;
        let (m, sobol) = with_noise_std(&file, 1.0, NoiseDraws::Sobol)?;
        assert_eq!(m.config["noise_draws"], "sobol");
        let (a, b) = (forecast(&sobol)?, forecast(&std::fs::read(&path)?)?);
        assert_ne!(a, b, "other draws give other samples");
        assert_eq!(a, forecast(&sobol)?, "the draws are seeded");
        let (back, _) = with_noise_std(
            &neurosym_nets::model_file::parse_model_file(&sobol)?,
            1.0,
            NoiseDraws::Iid,
        )?;
        assert!(
            back.config.get("noise_draws").is_none(),
            "iid is left out again"
        );
        let parse = |v: &str| <NoiseDraws as clap::ValueEnum>::from_str(v, false);
        assert_eq!(parse("sobol"), Ok(NoiseDraws::Sobol));
        assert!(parse("halton").is_err());
        Ok(())
    }
}
