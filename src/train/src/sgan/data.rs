//! The data of an SGAN-family run: the train, val and test windows of a leave-one-out scene (or
//! of the union of all five train / val splits), and the training samples with their NeuroSyM
//! pair weights (CND alpha, or the ablation's constant, by default the mean neighbour alpha).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, ensure};
use neurosym_core::cafe_windows::cafe_windows;
use neurosym_core::dataset::{EthUcyScene, Split, data_root};
use neurosym_core::qtc::QtcConfig;
use neurosym_core::window::{SceneWindow, WindowConfig, WindowSet};
use neurosym_nets::model_file::{AlphaMode, QtcSettings};
use neurosym_nets::sgan::{Pooling, SganConfig};
use neurosym_nets::sgan_predictor::PairWeighting;

use super::args::SganArgs;
use crate::batch::{Sample, make_samples, mean_neighbour_weight};

/// The windows and samples of a run.
pub(crate) struct SganData {
    /// Training samples (windows with their pair weights).
    pub(crate) train: Vec<Sample>,
    /// Validation samples.
    pub(crate) val: Vec<Sample>,
    /// Validation windows (the final evaluation's).
    pub(crate) val_windows: Vec<SceneWindow>,
    /// Test windows; empty for `--dataset all`.
    pub(crate) test_windows: Vec<SceneWindow>,
    /// The scenes whose train splits were used.
    pub(crate) train_scenes: Vec<String>,
    /// The QTC settings of the pair weights (none for SGAN).
    pub(crate) qtc: Option<QtcSettings>,
}

impl SganData {
    /// Loads the windows of `args` and weights them as `alpha_mode` says (for models whose pooling
    /// reads weights).
    pub(crate) fn load(
        args: &SganArgs,
        cfg: &SganConfig,
        qtc: QtcConfig,
        alpha_mode: AlphaMode,
    ) -> Result<Self> {
        let splits = load_splits(args, WindowConfig::sgan(args.pred_len))?;
        ensure!(
            !splits.train.is_empty() && !splits.val.is_empty(),
            "empty training or validation split"
        );
        // Weights with the CND alpha first (also the source of the ablation's constant).
        let cnd = QtcSettings {
            config: qtc,
            alpha_mode: AlphaMode::Cnd,
            alpha_constant: None,
        };
        let cnd_weighting = match cfg.pooling {
            Pooling::NeuroSym => Some(PairWeighting::new(&cnd)?),
            _ => None,
        };
        let mut train = make_samples(splits.train, cfg.obs_len, cnd_weighting.as_ref())?;
        let (settings, weighting) = match alpha_mode {
            AlphaMode::Cnd => (Some(cnd), cnd_weighting),
            AlphaMode::Constant => {
                let c = match args.alpha_constant {
                    Some(c) => c,
                    None => mean_neighbour_weight(&train, cfg.obs_len)
                        .context("no neighbour pairs for the constant")?,
                };
                let s = QtcSettings {
                    config: qtc,
                    alpha_mode: AlphaMode::Constant,
                    alpha_constant: Some(c),
                };
                let w = PairWeighting::new(&s)?;
                let windows: Vec<SceneWindow> = train.into_iter().map(|s| s.window).collect();
                train = make_samples(windows, cfg.obs_len, Some(&w))?;
                (Some(s), Some(w))
            }
            AlphaMode::None => (None, None),
        };
        let val = make_samples(splits.val.clone(), cfg.obs_len, weighting.as_ref())?;
        Ok(Self {
            train,
            val,
            val_windows: splits.val,
            test_windows: splits.test,
            train_scenes: splits.train_scenes,
            qtc: settings,
        })
    }
}

/// Train, val and test windows of a run, and the scenes whose train splits were used.
pub(crate) struct Splits {
    pub(crate) train: Vec<SceneWindow>,
    pub(crate) val: Vec<SceneWindow>,
    pub(crate) test: Vec<SceneWindow>,
    pub(crate) train_scenes: Vec<String>,
}

/// The windows of `--dataset` (a held-out scene, or `all`), at most `--max-windows` per split.
fn load_splits(args: &SganArgs, wcfg: WindowConfig) -> Result<Splits> {
    let root = data_root(args.run.data_root.as_deref());
    let limit = |mut w: Vec<SceneWindow>| {
        if let Some(m) = args.run.max_windows {
            w.truncate(m);
        }
        w
    };
    let mut splits = dataset_splits(&root, &args.dataset, wcfg)?;
    if args.cafe_repeat > 0 {
        add_cafe(&mut splits, &root, &wcfg, args.cafe_repeat)?;
    }
    splits.train = limit(splits.train);
    splits.val = limit(splits.val);
    splits.test = limit(splits.test);
    Ok(splits)
}

/// Where café windows say they come from: not one of the ETH/UCY files.
pub(crate) const CAFE_SOURCE: usize = usize::MAX;

/// Adds the café's train windows (`repeat` times) and val windows to `splits` (the café's test
/// windows stay out: they are only for reporting).
fn add_cafe(splits: &mut Splits, root: &Path, wcfg: &WindowConfig, repeat: usize) -> Result<()> {
    let train = cafe_windows(root, Split::Train, wcfg, CAFE_SOURCE)?;
    for _ in 0..repeat {
        splits.train.extend(train.iter().cloned());
    }
    add_cafe_val(splits, root, wcfg)?;
    splits.train_scenes.push("cafe".to_string());
    Ok(())
}

/// Adds the café's val windows to `splits.val`, as the trainer's validation reads them with
/// `--cafe-repeat` (for scoring a trained file on the same val).
pub(crate) fn add_cafe_val(splits: &mut Splits, root: &Path, wcfg: &WindowConfig) -> Result<()> {
    splits
        .val
        .extend(cafe_windows(root, Split::Val, wcfg, CAFE_SOURCE)?);
    Ok(())
}

/// The windows of a `--dataset` (a held-out scene, or `all`) under the data `root`.
pub(crate) fn dataset_splits(
    root: &std::path::Path,
    dataset: &str,
    wcfg: WindowConfig,
) -> Result<Splits> {
    if dataset == "all" {
        union_splits(root, wcfg)
    } else {
        leave_one_out(root, dataset.parse()?, wcfg)
    }
}

/// The union of the five train (val) splits: every recording's train (val) file once; no test.
fn union_splits(root: &std::path::Path, wcfg: WindowConfig) -> Result<Splits> {
    let train = union_windows(root, Split::Train, &wcfg)?;
    let val = union_windows(root, Split::Val, &wcfg)?;
    Ok(Splits {
        train,
        val,
        test: Vec::new(),
        train_scenes: EthUcyScene::ALL
            .iter()
            .map(|s| s.name().to_string())
            .collect(),
    })
}

/// Every ETH/UCY recording's `split` file once (the five scenes' split files, deduplicated by
/// name), as `--dataset all` reads them.
pub(crate) fn union_windows(
    root: &Path,
    split: Split,
    wcfg: &WindowConfig,
) -> Result<Vec<SceneWindow>> {
    let mut files: BTreeMap<std::ffi::OsString, PathBuf> = BTreeMap::new();
    for scene in EthUcyScene::ALL {
        for f in scene.split_files(root, split)? {
            if let Some(name) = f.file_name() {
                files.entry(name.to_owned()).or_insert(f);
            }
        }
    }
    Ok(WindowSet::from_files(files.into_values().collect(), *wcfg)?.windows)
}

/// Leave-one-out: train and val on the other four scenes, test on `scene`.
fn leave_one_out(root: &std::path::Path, scene: EthUcyScene, wcfg: WindowConfig) -> Result<Splits> {
    let load = |split| {
        WindowSet::eth_ucy(root, scene, split, wcfg)
            .with_context(|| format!("loading {scene} {} from {}", split.name(), root.display()))
    };
    Ok(Splits {
        train: load(Split::Train)?.windows,
        val: load(Split::Val)?.windows,
        test: load(Split::Test)?.windows,
        train_scenes: EthUcyScene::ALL
            .iter()
            .filter(|s| **s != scene)
            .map(|s| s.name().to_string())
            .collect(),
    })
}
