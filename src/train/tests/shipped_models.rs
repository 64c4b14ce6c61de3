//! Every model shipped under `models/results/` gives, through `neurosym-train eval`, exactly the
//! numbers of the results table it was shipped with (docs/results.md, "The fair comparison"; the
//! table's JSON lines are `RESULTS_TABLE`, made by `scripts/exp-table.sh`, or the file named by
//! `NEUROSYM_RESULTS_TABLE`). `scripts/ship-results.sh` runs this test after copying the models.

mod common;

use std::path::PathBuf;

use common::{TestResult, eval_json, repo_root};

/// The JSON lines behind docs/results.md's fair-comparison tables (update it with the table).
const RESULTS_TABLE: &str = "runs/exp/table-session4.jsonl";

#[test]
fn every_shipped_results_model_reproduces_the_table() -> TestResult {
    let root = repo_root();
    let table_path = std::env::var("NEUROSYM_RESULTS_TABLE")
        .map(PathBuf::from)
        .unwrap_or_else(|_| root.join(RESULTS_TABLE));
    let table = std::fs::read_to_string(&table_path)
        .map_err(|e| format!("{}: {e}", table_path.display()))?;
    let rows: Vec<serde_json::Value> = table
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(serde_json::from_str)
        .collect::<Result<_, _>>()?;

    let mut shipped: Vec<PathBuf> = std::fs::read_dir(root.join("models/results"))?
        .map(|e| e.map(|e| e.path()))
        .collect::<Result<_, _>>()?;
    shipped.retain(|p| p.extension().is_some_and(|x| x == "safetensors"));
    shipped.sort();
    assert!(
        !shipped.is_empty(),
        "no model files in models/results (the results table's shipped models)"
    );

    for file in &shipped {
        // <held-out scene>_<pred>_<arch>_s<seed>.safetensors, as in runs/exp/.
        let stem = file
            .file_stem()
            .and_then(|s| s.to_str())
            .ok_or("bad name")?;
        let mut parts = stem.splitn(3, '_');
        let scene = parts.next().ok_or("no scene in the name")?;
        let pred = parts.next().ok_or("no pred_len in the name")?;
        let table_model = format!("runs/exp/{stem}.safetensors");
        let row = rows
            .iter()
            .find(|r| r["model"] == table_model.as_str())
            .ok_or_else(|| {
                format!(
                    "{table_model} is shipped but not in {}",
                    table_path.display()
                )
            })?;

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
        // Exact: the evaluation is deterministic and the table holds the numbers eval printed.
        for key in ["ade", "fde", "de_std", "fde_std"] {
            let (g, w) = (
                got[key].as_f64().ok_or("eval gave no number")?,
                row[key].as_f64().ok_or("table has no number")?,
            );
            assert!(
                g.to_bits() == w.to_bits(),
                "{}: eval gives {key} {g}, {} says {w}",
                file.display(),
                table_path.display()
            );
        }
        assert_eq!(
            got["n_windows"],
            row["n_windows"],
            "{}: window count",
            file.display()
        );
    }
    println!(
        "{} shipped models checked against {}",
        shipped.len(),
        table_path.display()
    );
    Ok(())
}
