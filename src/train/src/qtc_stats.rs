//! `neurosym-train qtc-stats`: how the QTC threshold changes the state distribution on ETH/UCY
//! (spec §4): over every ordered pair of agents present in two consecutive frames of the chosen
//! split's files (each pair-step counted once, not once per overlapping window), the share of
//! states with at least one `0`, the distribution of the number of zeros, and the mean alpha.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use neurosym_core::dataset::{EthUcyScene, Split, data_root, read_eth_ucy};
use neurosym_core::qtc::{AlphaTable, Calculus, CndRule, QtcConfig, step::Quantiser};
use neurosym_core::window::round4;
use serde::Serialize;

/// Arguments of `neurosym-train qtc-stats`.
#[derive(Debug, Args)]
pub struct QtcStatsArgs {
    /// Scene whose split is read, or `all` (every recording's file once).
    #[arg(long, default_value = "all")]
    dataset: String,
    /// Split: train, val or test.
    #[arg(long, default_value = "train")]
    split: String,
    /// Thresholds q (metres per step), comma separated.
    #[arg(long, default_value = "0,0.01,0.02,0.05,0.1", value_delimiter = ',')]
    thresholds: Vec<f64>,
    /// Calculus.
    #[arg(long, default_value = "c")]
    calculus: String,
    /// Output format: table or json.
    #[arg(long, default_value = "table")]
    format: String,
    /// Data root; default $NEUROSYM_DATA or ../shared/datasets.
    #[arg(long, env = "NEUROSYM_DATA")]
    data_root: Option<PathBuf>,
}

/// The distribution at one threshold.
#[derive(Debug, Serialize)]
struct Row {
    threshold: f64,
    pair_steps: u64,
    degenerate: u64,
    /// Share of states with at least one `0` symbol.
    with_zero: f64,
    /// Share of states by number of zero symbols (index = zeros).
    by_zeros: Vec<f64>,
    /// Mean alpha (dominance CND) over the pair-steps.
    mean_alpha: f64,
    /// The five most frequent states and their shares.
    top_states: Vec<(String, f64)>,
}

/// Runs the measurement and prints it.
pub fn run(args: &QtcStatsArgs) -> Result<()> {
    let calculus: Calculus = args
        .calculus
        .parse()
        .map_err(|e| anyhow::anyhow!("--calculus: {e}"))?;
    let split: Split = args.split.parse()?;
    let root = data_root(args.data_root.as_deref());
    let scenes: Vec<EthUcyScene> = if args.dataset == "all" {
        EthUcyScene::ALL.to_vec()
    } else {
        vec![args.dataset.parse()?]
    };
    let mut files: BTreeMap<std::ffi::OsString, PathBuf> = BTreeMap::new();
    for s in scenes {
        for f in s.split_files(&root, split)? {
            if let Some(n) = f.file_name() {
                files.entry(n.to_owned()).or_insert(f);
            }
        }
    }
    // Frames of every file: (frame -> [(ped, x, y)]) in frame order.
    let mut recordings = Vec::new();
    for f in files.values() {
        let mut by_frame: BTreeMap<i64, Vec<(i64, [f64; 2])>> = BTreeMap::new();
        for r in read_eth_ucy(f).with_context(|| format!("reading {}", f.display()))? {
            by_frame
                .entry(r.frame)
                .or_default()
                .push((r.ped, [round4(r.x), round4(r.y)]));
        }
        recordings.push(by_frame.into_values().collect::<Vec<_>>());
    }
    let alpha = AlphaTable::new(calculus, CndRule::Dominance);
    let mut rows = Vec::new();
    for &q in &args.thresholds {
        let cfg = QtcConfig {
            calculus,
            threshold: q,
            ..QtcConfig::default()
        };
        let quant = Quantiser::new(&cfg).map_err(|e| anyhow::anyhow!("{e}"))?;
        let mut counts: BTreeMap<u16, u64> = BTreeMap::new();
        let (mut n, mut degenerate, mut alpha_sum) = (0u64, 0u64, 0f64);
        for frames in &recordings {
            for pair in frames.windows(2) {
                let (prev, now) = (&pair[0], &pair[1]);
                // Agents present at both frames.
                let both: Vec<([f64; 2], [f64; 2])> = prev
                    .iter()
                    .filter_map(|(id, p)| now.iter().find(|(j, _)| j == id).map(|(_, q)| (*p, *q)))
                    .collect();
                for (i, k) in both.iter().enumerate() {
                    for (j, l) in both.iter().enumerate() {
                        if i == j {
                            continue;
                        }
                        let (code, deg) = quant.index(k.0, k.1, l.0, l.1);
                        *counts.entry(code).or_default() += 1;
                        alpha_sum += alpha.get(code).unwrap_or(0.0) as f64;
                        degenerate += deg as u64;
                        n += 1;
                    }
                }
            }
        }
        let mut by_zeros = vec![0f64; calculus.max_symbols() + 1];
        let mut top: Vec<(String, u64)> = Vec::new();
        for (&code, &c) in &counts {
            let state = calculus.state(code).context("state index out of range")?;
            by_zeros[state.n_zero()] += c as f64 / n.max(1) as f64;
            top.push((state.to_string(), c));
        }
        top.sort_by_key(|t| std::cmp::Reverse(t.1));
        let with_zero = 1.0 - by_zeros[0];
        rows.push(Row {
            threshold: q,
            pair_steps: n,
            degenerate,
            with_zero,
            by_zeros,
            mean_alpha: alpha_sum / n.max(1) as f64,
            top_states: top
                .into_iter()
                .take(5)
                .map(|(s, c)| (s, c as f64 / n.max(1) as f64))
                .collect(),
        });
    }
    let mut out = std::io::stdout().lock();
    if args.format == "json" {
        writeln!(out, "{}", serde_json::to_string_pretty(&rows)?)?;
        return Ok(());
    }
    writeln!(
        out,
        "QTC {} on ETH/UCY {} ({}), {} files",
        calculus.name(),
        args.split,
        args.dataset,
        files.len()
    )?;
    let zeros: Vec<String> = (0..=calculus.max_symbols())
        .map(|z| format!("{z} zeros"))
        .collect();
    writeln!(
        out,
        "| q (m) | pair-steps | with a 0 | {} | mean alpha | most frequent |",
        zeros.join(" | ")
    )?;
    writeln!(out, "|{}", "---|".repeat(5 + zeros.len()))?;
    for r in &rows {
        let z: Vec<String> = r
            .by_zeros
            .iter()
            .map(|v| format!("{:.1}%", 100.0 * v))
            .collect();
        let top: Vec<String> = r
            .top_states
            .iter()
            .take(3)
            .map(|(s, v)| format!("`{s}` {:.1}%", 100.0 * v))
            .collect();
        writeln!(
            out,
            "| {} | {} | {:.1}% | {} | {:.4} | {} |",
            r.threshold,
            r.pair_steps,
            100.0 * r.with_zero,
            z.join(" | "),
            r.mean_alpha,
            top.join(", ")
        )?;
    }
    Ok(())
}
