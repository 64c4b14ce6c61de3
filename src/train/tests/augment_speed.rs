//! `--augment-speed` end to end: it changes what a run learns, its off value reproduces a plain
//! `--augment` run bit for bit, the café switch scales only the ETH/UCY windows, up-only draws
//! other scales, and the recipe records each.

mod common;

use std::collections::BTreeMap;
use std::path::Path;

use common::{TestResult, run_ok, tensors};
use neurosym_nets::model_file::read_model_file;

/// A tiny augmented run (8 iterations) plus `extra` flags, into `out`: batches of 4 of 24 zara1
/// windows, or with `cafe` batches of 64 of every zara1 leave-one-out train window and the café's
/// (`--max-windows` would cut the café's, which come last).
fn train(out: &Path, cafe: bool, extra: &[&str]) -> TestResult {
    let mut args: Vec<&str> = "sgan --arch neurosym-sgan --dataset zara1 --pred-len 8 \
        --iterations 8 --best-k 3 --final-eval none --quiet --seed 5 --qtc-threshold 0.01 --augment"
        .split_whitespace()
        .collect();
    args.extend(if cafe {
        "--cafe-repeat 1 --batch-size 64 --val-every 8".split_whitespace()
    } else {
        "--batch-size 4 --max-windows 24".split_whitespace()
    });
    args.extend(extra);
    run_ok(common::train_cmd(&args, out))
}

/// A manifest's `training.recipe`.
type Recipe = BTreeMap<String, serde_json::Value>;

/// `training.recipe` of the model file at `path`.
fn recipe(path: &Path) -> Result<Recipe, Box<dyn std::error::Error>> {
    let manifest = read_model_file(path)?.manifest;
    Ok(manifest.training.ok_or("no training info")?.recipe)
}

#[test]
fn speed_augmentation_changes_the_run_and_is_off_at_one() -> TestResult {
    let dir = tempfile::tempdir()?;
    let (plain, one, two) = (
        dir.path().join("plain.safetensors"),
        dir.path().join("one.safetensors"),
        dir.path().join("two.safetensors"),
    );
    train(&plain, false, &[])?;
    train(&one, false, &["--augment-speed", "1"])?;
    train(&two, false, &["--augment-speed", "2"])?;
    assert_eq!(tensors(&plain)?, tensors(&one)?, "F = 1 is the plain run");
    assert_ne!(
        tensors(&plain)?,
        tensors(&two)?,
        "F = 2 trains on other scenes"
    );
    assert!(!recipe(&plain)?.contains_key("augment_speed"));
    assert_eq!(recipe(&two)?["augment_speed"], 2.0);
    Ok(())
}

#[test]
fn the_cafe_switch_scales_only_the_eth_ucy_windows() -> TestResult {
    let dir = tempfile::tempdir()?;
    let path = |n: &str| dir.path().join(format!("{n}.safetensors"));
    // Without café windows the switch has nothing to leave out: the same run. With them it
    // changes what the café windows look like, so the run.
    for (cafe, plain, skip) in [(false, "a", "b"), (true, "c", "d")] {
        let sp2 = ["--augment-speed", "2"];
        train(&path(plain), cafe, &sp2)?;
        train(
            &path(skip),
            cafe,
            &[&sp2[..], &["--augment-speed-skip-cafe"]].concat(),
        )?;
        let same = tensors(&path(plain))? == tensors(&path(skip))?;
        assert_eq!(same, !cafe, "café windows in the run: {cafe}");
    }
    assert_eq!(recipe(&path("d"))?["augment_speed_skip_cafe"], true);
    assert!(!recipe(&path("c"))?.contains_key("augment_speed_skip_cafe"));
    Ok(())
}

#[test]
fn up_only_changes_the_run_and_is_recorded() -> TestResult {
    let dir = tempfile::tempdir()?;
    let (both, up) = (
        dir.path().join("both.safetensors"),
        dir.path().join("up.safetensors"),
    );
    train(&both, false, &["--augment-speed", "2"])?;
    train(
        &up,
        false,
        &["--augment-speed", "2", "--augment-speed-up-only"],
    )?;
    assert_ne!(tensors(&both)?, tensors(&up)?, "other scales, another run");
    assert_eq!(recipe(&up)?["augment_speed_up_only"], true);
    assert!(!recipe(&both)?.contains_key("augment_speed_up_only"));
    Ok(())
}
