//! `neurosym-train record-held-out`: writes a recipe's leave-one-out test numbers into the
//! manifest of a model trained with that recipe (issue 14: the shipped defaults are trained on all
//! five train splits, so their own test numbers mean nothing; what tells a user how good the recipe
//! is, is the same recipe held out scene by scene).
//!
//! The numbers come from the JSON lines that `scripts/recipe-table.sh` writes (one evaluation per
//! line: `row`, `scene`, `split`, `pred`, `protocol`, `samples`, `ade`, `fde`, …). The rows whose
//! name starts with `--rows` are the recipe's training seeds: per scene their mean, and the mean of
//! those over the scenes (AVG). Every other row of the table (CV, CV-S, the released SGAN) is kept
//! beside them as a baseline, with its scenes and AVG. The result goes to
//! `training.recipe.held_out` (one entry per table), and nothing else in the file changes.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail, ensure};
use clap::Args;
use serde::{Deserialize, Serialize};

use neurosym_nets::model_file::{model_file_bytes, read_model_file, write_atomically};

/// Arguments of `neurosym-train record-held-out`.
#[derive(Debug, Args)]
pub struct HeldOutArgs {
    /// The model file whose manifest gets the numbers.
    #[arg(long)]
    pub model: PathBuf,
    /// The tables (JSON lines of `scripts/recipe-table.sh`, test split), e.g. one per protocol.
    #[arg(long, required = true)]
    pub table: Vec<PathBuf>,
    /// The recipe's rows: every row whose name starts with this (one per training seed).
    #[arg(long, default_value = "NeuroSyM-SGAN recipe, seed")]
    pub rows: String,
    /// Where to write the model file [default: --model, replaced atomically].
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// One line of a table.
#[derive(Debug, Clone, Deserialize)]
struct Line {
    row: String,
    scene: String,
    split: String,
    pred: usize,
    protocol: String,
    samples: usize,
    ade: f64,
    fde: f64,
}

/// ADE / FDE in metres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
struct Score {
    ade: f64,
    fde: f64,
}

/// A row's numbers: per scene and their mean over the scenes.
#[derive(Debug, Clone, PartialEq, Serialize)]
struct Scored {
    scenes: BTreeMap<String, Score>,
    avg: Score,
}

/// What one table contributes to the manifest.
#[derive(Debug, Clone, PartialEq, Serialize)]
struct HeldOutTable {
    source: String,
    split: String,
    pred: usize,
    protocol: String,
    /// How many training seeds the recipe's numbers are the mean of.
    seeds: usize,
    samples: usize,
    recipe: Scored,
    baselines: BTreeMap<String, Scored>,
}

/// The mean of `scores`.
fn mean(scores: &[Score]) -> Score {
    let n = scores.len() as f64;
    Score {
        ade: scores.iter().map(|s| s.ade).sum::<f64>() / n,
        fde: scores.iter().map(|s| s.fde).sum::<f64>() / n,
    }
}

/// Per scene, the mean of `lines`' scores; and their AVG over the scenes.
fn scored(lines: &[&Line]) -> Scored {
    let mut by_scene: BTreeMap<String, Vec<Score>> = BTreeMap::new();
    for l in lines {
        by_scene.entry(l.scene.clone()).or_default().push(Score {
            ade: l.ade,
            fde: l.fde,
        });
    }
    let scenes: BTreeMap<String, Score> =
        by_scene.iter().map(|(s, v)| (s.clone(), mean(v))).collect();
    let avg = mean(&scenes.values().copied().collect::<Vec<_>>());
    Scored { scenes, avg }
}

/// The lines of the table at `path`.
fn read_lines(path: &Path) -> Result<Vec<Line>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    text.lines()
        .filter(|l| !l.trim().is_empty())
        .enumerate()
        .map(|(i, l)| {
            serde_json::from_str(l).with_context(|| format!("{}:{}", path.display(), i + 1))
        })
        .collect()
}

/// Reads and summarises one table for a model of horizon `pred_len`.
fn summarise(path: &Path, rows: &str, pred_len: usize) -> Result<HeldOutTable> {
    let lines = read_lines(path)?;
    let Some(first) = lines.first() else {
        bail!("{} has no lines", path.display());
    };
    for l in &lines {
        ensure!(
            l.split == first.split && l.pred == first.pred && l.protocol == first.protocol,
            "{} mixes splits, horizons or protocols ({} {} {} and {} {} {})",
            path.display(),
            first.split,
            first.pred,
            first.protocol,
            l.split,
            l.pred,
            l.protocol
        );
    }
    ensure!(
        first.split == "test",
        "{} is a {} table, not test",
        path.display(),
        first.split
    );
    ensure!(
        first.pred == pred_len,
        "{} is for pred {}, the model predicts {pred_len} steps",
        path.display(),
        first.pred
    );
    let (recipe, others): (Vec<&Line>, Vec<&Line>) =
        lines.iter().partition(|l| l.row.starts_with(rows));
    ensure!(
        !recipe.is_empty(),
        "{} has no row starting with {rows:?}",
        path.display()
    );
    let seeds = seed_count(&recipe, path)?;
    let mut baseline_rows: BTreeMap<String, Vec<&Line>> = BTreeMap::new();
    for l in others {
        baseline_rows.entry(l.row.clone()).or_default().push(l);
    }
    Ok(HeldOutTable {
        source: path.display().to_string(),
        split: first.split.clone(),
        pred: first.pred,
        protocol: first.protocol.clone(),
        seeds,
        samples: recipe[0].samples,
        recipe: scored(&recipe),
        baselines: baseline_rows
            .iter()
            .map(|(r, v)| (r.clone(), scored(v)))
            .collect(),
    })
}

/// The number of seeds behind every scene of the recipe's rows (the same for every scene).
fn seed_count(recipe: &[&Line], path: &Path) -> Result<usize> {
    let mut per_scene: BTreeMap<&str, usize> = BTreeMap::new();
    for l in recipe {
        *per_scene.entry(&l.scene).or_default() += 1;
    }
    let counts: Vec<usize> = per_scene.values().copied().collect();
    ensure!(
        counts.iter().all(|&c| c == counts[0]),
        "{}: the recipe's scenes have different numbers of seeds ({per_scene:?})",
        path.display()
    );
    Ok(counts[0])
}

/// Runs `record-held-out`.
pub fn run(args: &HeldOutArgs) -> Result<()> {
    let file = read_model_file(&args.model)
        .with_context(|| format!("reading {}", args.model.display()))?;
    let mut manifest = file.manifest.clone();
    let tables = args
        .table
        .iter()
        .map(|t| summarise(t, &args.rows, manifest.pred_len))
        .collect::<Result<Vec<_>>>()?;
    for t in &tables {
        eprintln!(
            "{} pred {} {} protocol, mean of {} seeds: AVG ADE {:.3} FDE {:.3}",
            t.source, t.pred, t.protocol, t.seeds, t.recipe.avg.ade, t.recipe.avg.fde
        );
    }
    let training = manifest
        .training
        .as_mut()
        .context("the model file has no training record")?;
    training.recipe.insert(
        "held_out".into(),
        serde_json::json!({
            "what": "the same recipe trained with each ETH/UCY scene held out in turn, scored on \
                     that scene's test split (best of K); recipe = mean over its training seeds",
            "tables": tables,
        }),
    );
    let bytes = model_file_bytes(&manifest, &file.tensors)?;
    write_atomically(args.out.as_ref().unwrap_or(&args.model), &bytes)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(row: &str, scene: &str, ade: f64) -> String {
        format!(
            r#"{{"row":"{row}","scene":"{scene}","split":"test","pred":12,"protocol":"scene","samples":20,"ade":{ade},"fde":{}}}"#,
            2.0 * ade
        )
    }

    fn table(lines: &[String]) -> Result<(tempfile::TempDir, PathBuf)> {
        let dir = tempfile::tempdir()?;
        let path = dir.path().join("t.jsonl");
        std::fs::write(&path, lines.join("\n"))?;
        Ok((dir, path))
    }

    #[test]
    fn the_recipe_is_the_mean_of_its_seeds_and_baselines_are_kept() -> Result<()> {
        let (_dir, path) = table(&[
            line("CV, K = 1", "eth", 1.0),
            line("CV, K = 1", "hotel", 0.5),
            line("R, seed 0", "eth", 0.6),
            line("R, seed 1", "eth", 0.8),
            line("R, seed 0", "hotel", 0.2),
            line("R, seed 1", "hotel", 0.4),
        ])?;
        let t = summarise(&path, "R, seed", 12)?;
        assert_eq!(t.seeds, 2);
        assert!((t.recipe.scenes["eth"].ade - 0.7).abs() < 1e-12);
        assert!((t.recipe.avg.ade - 0.5).abs() < 1e-12);
        assert!((t.recipe.avg.fde - 1.0).abs() < 1e-12);
        assert!((t.baselines["CV, K = 1"].avg.ade - 0.75).abs() < 1e-12);
        Ok(())
    }

    /// The error message of `result`, which must be an error.
    fn refused(result: Result<HeldOutTable>) -> Result<String> {
        match result {
            Ok(t) => bail!("accepted: {t:?}"),
            Err(e) => Ok(e.to_string()),
        }
    }

    #[test]
    fn a_wrong_horizon_or_uneven_seeds_are_refused() -> Result<()> {
        let (_dir, path) = table(&[line("R, seed 0", "eth", 0.6)])?;
        let err = refused(summarise(&path, "R, seed", 8))?;
        assert!(err.contains("pred 12, the model predicts 8"), "{err}");
        let (_dir, path) = table(&[
            line("R, seed 0", "eth", 0.6),
            line("R, seed 1", "eth", 0.6),
            line("R, seed 0", "hotel", 0.6),
        ])?;
        let err = refused(summarise(&path, "R, seed", 12))?;
        assert!(err.contains("different numbers of seeds"), "{err}");
        let err = refused(summarise(&path, "Q", 12))?;
        assert!(err.contains("no row starting with"), "{err}");
        Ok(())
    }
}
