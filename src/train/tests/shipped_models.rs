//! Every model shipped under `models/results/` gives, through `neurosym-train eval`, the numbers
//! of the results table it was shipped with (docs/results.md), to float rounding (1e-6 m). Each shipped set is a
//! folder of `<held-out scene>_<pred>_<rest>.safetensors` files copied from a runs folder, and the
//! JSON lines of its table (made by `scripts/exp-table.sh` or `scripts/recipe-table.sh`) hold a row
//! per (runs-folder model, scene) with what eval printed. `scripts/ship-results.sh` copies the
//! models and runs this test.

mod common;

use std::path::{Path, PathBuf};

use common::{TestResult, eval_json, repo_root};

/// How far (m) a shipped model's evaluation may lie from its table: float rounding of the kernels,
/// three orders below the tables' printed millimetres.
const TABLE_TOL: f64 = 1e-6;

/// One shipped set: its folder, its tables' JSON lines, and the runs-folder model (the tables'
/// `model`) that a shipped `<scene>_<pred>_<arch>_s0` was copied from.
struct ShippedSet {
    dir: &'static str,
    tables: &'static [&'static str],
    source: fn(scene: &str, pred: &str, arch: &str) -> String,
}

/// The shipped sets (update a set's tables with docs/results.md).
const SHIPPED: &[ShippedSet] = &[
    // "The fair comparison" (session 4, 500 iterations), re-scored by session 8's kernels.
    ShippedSet {
        dir: "models/results",
        tables: &["runs/exp/table-session8.jsonl"],
        source: |scene, pred, arch| format!("runs/exp/{scene}_{pred}_{arch}_s0.safetensors"),
    },
    // "The CV-residual recipe": the seed-0 leave-one-out models, test split, scene protocol.
    ShippedSet {
        dir: "models/results/recipe",
        tables: &[
            "runs/recipe/table-test-12-scene.jsonl",
            "runs/recipe/table-test-8-scene.jsonl",
        ],
        source: |scene, pred, arch| match arch {
            "neurosym-sgan" => format!("runs/recipe/{scene}_{pred}_recipe_s0.safetensors"),
            _ => format!("runs/recipe/{scene}_{pred}_recipe_{arch}_s0.safetensors"),
        },
    },
];

#[test]
fn every_shipped_results_model_reproduces_its_table() -> TestResult {
    let root = repo_root();
    for set in SHIPPED {
        let rows = table_rows(&root, set.tables)?;
        let shipped = shipped_files(&root.join(set.dir))?;
        assert!(!shipped.is_empty(), "no model files in {}", set.dir);
        for file in &shipped {
            check_one(file, set, &rows)?;
        }
        println!("{}: {} models match their tables", set.dir, shipped.len());
    }
    Ok(())
}

/// The rows of `tables` (those that exist; a set's models must each find one).
fn table_rows(
    root: &Path,
    tables: &[&str],
) -> Result<Vec<serde_json::Value>, Box<dyn std::error::Error>> {
    let mut rows = Vec::new();
    for t in tables {
        let Ok(text) = std::fs::read_to_string(root.join(t)) else {
            continue;
        };
        for line in text.lines().filter(|l| !l.trim().is_empty()) {
            rows.push(serde_json::from_str(line)?);
        }
    }
    Ok(rows)
}

/// The `.safetensors` files directly in `dir`, sorted.
fn shipped_files(dir: &Path) -> Result<Vec<PathBuf>, Box<dyn std::error::Error>> {
    let mut shipped: Vec<PathBuf> = std::fs::read_dir(dir)?
        .map(|e| e.map(|e| e.path()))
        .collect::<Result<_, _>>()?;
    shipped.retain(|p| p.extension().is_some_and(|x| x == "safetensors"));
    shipped.sort();
    Ok(shipped)
}

/// Evaluates one shipped file as its table did and compares every number, bit for bit.
fn check_one(file: &Path, set: &ShippedSet, rows: &[serde_json::Value]) -> TestResult {
    let stem = file
        .file_stem()
        .and_then(|s| s.to_str())
        .ok_or("bad name")?;
    // <held-out scene>_<pred>_<arch>_s0
    let mut parts = stem.splitn(3, '_');
    let scene = parts.next().ok_or("no scene in the name")?;
    let pred = parts.next().ok_or("no pred_len in the name")?;
    let arch = parts
        .next()
        .and_then(|r| r.strip_suffix("_s0"))
        .ok_or("no arch in the name")?;
    let table_model = (set.source)(scene, pred, arch);
    let row = rows
        .iter()
        .find(|r| r["model"] == table_model.as_str() && r["scene"] == scene)
        .ok_or_else(|| format!("{table_model} is shipped but in none of {:?}", set.tables))?;
    let report = eval_json(
        &[
            "--dataset",
            scene,
            "--pred-len",
            pred,
            "--samples",
            "20",
            "--protocol",
            "scene",
            "--seed",
            "0",
        ],
        file,
    )?;
    let got = &report["scenes"][scene];
    // The evaluation is deterministic and the table holds the numbers eval printed, with the
    // kernels of the session that made it; a later fast-path change that keeps forecasts within
    // float rounding (the factorised pooling of issue 29 moved them by ~3e-8 m) may move the
    // last digits, so within TABLE_TOL.
    for key in ["ade", "fde", "de_std", "fde_std"] {
        let (g, w) = (
            got[key].as_f64().ok_or("eval gave no number")?,
            row[key].as_f64().ok_or("table has no number")?,
        );
        assert!(
            (g - w).abs() <= TABLE_TOL,
            "{}: eval gives {key} {g}, its table says {w}",
            file.display()
        );
    }
    assert_eq!(
        got["n_windows"],
        row["n_windows"],
        "{}: window count",
        file.display()
    );
    Ok(())
}
