//! The shipped DA-RNN models (`models/{darnn,neurosym-darnn}-cafe-h{8,13}.safetensors`) give,
//! through `neurosym-train eval --dataset jrdb-cafe`, exactly the numbers of the run they were copied
//! from in the DA-RNN results table (docs/darnn.md §7; the table's JSON lines are `TABLE`, made by
//! `scripts/darnn-table.sh`).

mod common;

use common::{TestResult, eval_json, repo_root};

/// The JSON lines behind the displacement-recipe table of docs/darnn.md §7 and docs/results.md.
const TABLE: &str = "runs/darnn-recipe/table.jsonl";

/// Shipped model, horizon, and the run (a row of `TABLE`) it is a copy of: per architecture and
/// horizon, the seed with the lowest val ADE (seed 2 in all four).
const SHIPPED: [(&str, usize, &str); 4] = [
    (
        "darnn-cafe-h8",
        8,
        "runs/darnn-recipe/final/h8_darnn_s2.safetensors",
    ),
    (
        "neurosym-darnn-cafe-h8",
        8,
        "runs/darnn-recipe/final/h8_neurosym-darnn_s2.safetensors",
    ),
    (
        "darnn-cafe-h13",
        13,
        "runs/darnn-recipe/final/h13_darnn_s2.safetensors",
    ),
    (
        "neurosym-darnn-cafe-h13",
        13,
        "runs/darnn-recipe/final/h13_neurosym-darnn_s2.safetensors",
    ),
];

#[test]
fn every_shipped_darnn_model_reproduces_the_table() -> TestResult {
    let root = repo_root();
    let table = std::fs::read_to_string(root.join(TABLE))?;
    let rows: Vec<serde_json::Value> = table
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(serde_json::from_str)
        .collect::<Result<_, _>>()?;
    for (name, h, run) in SHIPPED {
        let row = rows
            .iter()
            .find(|r| r["model"] == run && r["pred_len"] == h)
            .ok_or_else(|| format!("{run} (H {h}) is not in {TABLE}"))?;
        let file = root.join("models").join(format!("{name}.safetensors"));
        let report = eval_json(
            &["--dataset", "jrdb-cafe", "--pred-len", &h.to_string()],
            &file,
        )?;
        for split in ["val", "test"] {
            for key in ["rmse", "mae", "ade", "fde"] {
                let (g, w) = (
                    report[split][key].as_f64().ok_or("eval gave no number")?,
                    row[split][key].as_f64().ok_or("table has no number")?,
                );
                // Exact: the evaluation is deterministic and the table holds what eval printed.
                assert!(
                    g.to_bits() == w.to_bits(),
                    "{name}: eval gives {split} {key} {g}, {TABLE} says {w} for {run}"
                );
            }
            assert_eq!(report[split]["n_windows"], row[split]["n_windows"]);
        }
        assert_eq!(report["architecture"], row["architecture"]);
    }
    Ok(())
}
