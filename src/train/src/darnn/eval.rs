//! `neurosym-train eval --dataset jrdb-cafe`: RMSE, MAE, ADE, FDE of a DA-RNN model file, or of
//! `cv`, on the café windows (val and test splits of the chronological split).
//!
//! A model file is evaluated on the windows its own configuration defines (T, radius, n*, QTC
//! settings) at `--pred-len` steps (≤ its trained horizon). `cv` uses T = 5 and the default
//! clusters; the kept windows depend only on T, H and the centre's presence, so they are the same
//! windows a DA-RNN with T = 5 is scored on.

use std::io::Write;
use std::path::Path;

use anyhow::{Context, Result, bail, ensure};
use neurosym_core::cluster::{ClusterConfig, ClusterWindow};
use neurosym_core::dataset::data_root;
use neurosym_core::qtc::QtcConfig;
use neurosym_nets::darnn::{DarnnConfig, DarnnPredictor};
use neurosym_nets::model_file::read_model_file;
use neurosym_nets::predictor::Architecture;
use serde::Serialize;

use super::{DarnnMetrics, cv_predictions, load_cafe, metrics};
use crate::report_format::Format;

#[derive(Debug, Serialize)]
struct Report {
    model: String,
    architecture: String,
    obs_len: usize,
    pred_len: usize,
    val: DarnnMetrics,
    test: DarnnMetrics,
}

/// Runs the evaluation of `model` (`cv` or a DA-RNN model file) at `pred_len` steps and prints it.
pub fn run(model: &str, pred_len: usize, root: Option<&Path>, format: Format) -> Result<()> {
    let report = evaluate(model, pred_len, root)?;
    let mut out = std::io::stdout().lock();
    match format {
        Format::Json => writeln!(out, "{}", serde_json::to_string_pretty(&report)?)?,
        Format::Table => {
            writeln!(
                out,
                "model {} ({}), jrdb-cafe, obs {} pred {}\n",
                report.model, report.architecture, report.obs_len, report.pred_len
            )?;
            writeln!(out, "| split | RMSE | MAE | ADE | FDE | windows |")?;
            writeln!(out, "|---|---|---|---|---|---|")?;
            for (name, m) in [("val", &report.val), ("test", &report.test)] {
                writeln!(
                    out,
                    "| {name} | {:.3} | {:.3} | {:.3} | {:.3} | {} |",
                    m.rmse, m.mae, m.ade, m.fde, m.n_windows
                )?;
            }
        }
    }
    Ok(())
}

fn evaluate(model: &str, pred_len: usize, root: Option<&Path>) -> Result<Report> {
    ensure!(pred_len > 0, "--pred-len must be >= 1");
    let root = data_root(root);
    if model == "cv" {
        let cfg = DarnnConfig::spec(pred_len, false);
        let data = load_cafe(
            &root,
            ClusterConfig::default(),
            &QtcConfig::default(),
            cfg.obs_len,
            pred_len,
        )?;
        let score = |w: &[ClusterWindow]| {
            let refs: Vec<&ClusterWindow> = w.iter().collect();
            metrics(&cv_predictions(&refs, pred_len), &refs, pred_len)
        };
        return Ok(Report {
            model: "cv".into(),
            architecture: "cv".into(),
            obs_len: cfg.obs_len,
            pred_len,
            val: score(&data.splits.val)?,
            test: score(&data.splits.test)?,
        });
    }
    let path = Path::new(model);
    let file = read_model_file(path).with_context(|| format!("loading {}", path.display()))?;
    let arch = file.manifest.architecture;
    if !matches!(arch, Architecture::Darnn | Architecture::NeurosymDarnn) {
        bail!("--dataset jrdb-cafe evaluates DA-RNN model files and cv; {model} is {arch}");
    }
    let name = path.file_stem().and_then(|s| s.to_str()).unwrap_or("model");
    let predictor = DarnnPredictor::from_manifest(name, &file.manifest, file.tensors)?;
    let cfg = predictor.net().config().clone();
    ensure!(
        pred_len <= cfg.pred_len,
        "{model} predicts {} steps; --pred-len {pred_len} is longer",
        cfg.pred_len
    );
    let qtc = file.manifest.qtc.map(|q| q.config).unwrap_or_default();
    let data = load_cafe(
        &root,
        ClusterConfig {
            radius: cfg.radius,
            n_star: cfg.n_star,
        },
        &qtc,
        cfg.obs_len,
        pred_len,
    )?;
    let score = |w: &[ClusterWindow]| -> Result<DarnnMetrics> {
        let refs: Vec<&ClusterWindow> = w.iter().collect();
        metrics(
            &predictor.predict_windows(&refs, pred_len)?,
            &refs,
            pred_len,
        )
    };
    Ok(Report {
        model: model.to_string(),
        architecture: arch.to_string(),
        obs_len: cfg.obs_len,
        pred_len,
        val: score(&data.splits.val)?,
        test: score(&data.splits.test)?,
    })
}
