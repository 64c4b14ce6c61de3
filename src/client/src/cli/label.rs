//! `neurosym label`: sends a scene file (a JSON `Snapshot`) to the server's QTC labeller
//! (`neurosym/v1/qtc`) and prints the pairwise QTC states and alpha weights, as a table (one
//! line per ordered pair) or as the full JSON reply.

use std::io::Write;
use std::path::PathBuf;

use anyhow::Context;
use clap::{Args, ValueEnum};
use neurosym_proto::{Q12, QtcCalculus, QtcLabels, QtcParams};

use super::online::{OnlineArgs, OutputFormat};
use super::predict::read_scene;

/// `--calculus` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum CalculusArg {
    /// QTC_B.
    B,
    /// QTC_C.
    C,
    /// QTC_BC.
    Bc,
    /// QTC_C2.
    C2,
}

impl From<CalculusArg> for QtcCalculus {
    fn from(c: CalculusArg) -> Self {
        match c {
            CalculusArg::B => QtcCalculus::B,
            CalculusArg::C => QtcCalculus::C,
            CalculusArg::Bc => QtcCalculus::Bc,
            CalculusArg::C2 => QtcCalculus::C2,
        }
    }
}

/// `--q12` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Q12Arg {
    /// The displacement projected on the line between the agents.
    Projection,
    /// The change of distance to the other agent's previous position.
    Distance,
}

impl From<Q12Arg> for Q12 {
    fn from(q: Q12Arg) -> Self {
        match q {
            Q12Arg::Projection => Q12::Projection,
            Q12Arg::Distance => Q12::Distance,
        }
    }
}

/// Arguments of `neurosym label`. Every labelling option defaults to the server's default
/// model's setting.
#[derive(Debug, Clone, Args)]
pub struct LabelArgs {
    /// The scene: a JSON `Snapshot` file (see examples/scene-*.json); `-` reads standard input.
    #[arg(long, value_name = "FILE")]
    pub scene: PathBuf,
    /// QTC calculus.
    #[arg(long, value_enum)]
    pub calculus: Option<CalculusArg>,
    /// Threshold q in metres per step.
    #[arg(long)]
    pub threshold: Option<f64>,
    /// Rule for q1 and q2.
    #[arg(long = "q12", value_enum)]
    pub q12: Option<Q12Arg>,
    /// Frames in the window (resampled to the model's step, ending at the scene's stamp).
    #[arg(long)]
    pub frames: Option<u32>,
    /// Only the pairs that involve one of these agents (comma-separated ids).
    #[arg(long, value_delimiter = ',')]
    pub ids: Option<Vec<String>>,
    /// Codec, output format and connection.
    #[command(flatten)]
    pub online: OnlineArgs,
}

impl LabelArgs {
    /// The selector parameters these flags ask for.
    pub fn params(&self) -> QtcParams {
        QtcParams {
            calculus: self.calculus.map(Into::into),
            threshold: self.threshold,
            q12: self.q12.map(Into::into),
            frames: self.frames,
            ids: self.ids.clone(),
        }
    }
}

/// Writes the labels as a table: a header, then per ordered pair its states and last alpha.
pub fn write_table(labels: &QtcLabels, mut out: impl Write) -> std::io::Result<()> {
    let block = &labels.interactions;
    writeln!(
        out,
        "qtc {}: {} (threshold {} m, q12 {}), {} frames of {} s, {} pairs",
        labels.request_id,
        block.calculus,
        block.threshold,
        labels.q12_rule.as_str(),
        labels.frames,
        labels.time_step,
        block.pairs.len()
    )?;
    let width = block
        .pairs
        .iter()
        .map(|p| p.ego.len() + p.other.len() + 4)
        .max()
        .unwrap_or(4);
    for pair in &block.pairs {
        let name = format!("{} -> {}", pair.ego, pair.other);
        let alpha = pair.alpha.last().copied().unwrap_or(0.0);
        writeln!(
            out,
            "{name:<width$}  {}  alpha {alpha:.3}",
            pair.states.join(" ")
        )?;
    }
    for w in &labels.warnings {
        match &w.agent {
            Some(agent) => writeln!(out, "warning {} ({agent}): {}", w.code, w.message)?,
            None => writeln!(out, "warning {}: {}", w.code, w.message)?,
        }
    }
    Ok(())
}

/// `neurosym label`: reads the scene, asks the labeller, prints the labels. Exit code 0;
/// failures are returned as errors (a server error reply as a `ClientError::Server`).
pub async fn run(args: &LabelArgs, mut out: impl Write) -> anyhow::Result<u8> {
    let snapshot = read_scene(&args.scene)?;
    let client = args.online.connect(false).await?;
    let labels = client
        .label(&snapshot, &args.params())
        .await
        .with_context(|| format!("labelling {}", args.scene.display()))?;
    match args.online.format {
        OutputFormat::Table => write_table(&labels, &mut out)?,
        OutputFormat::Json => {
            serde_json::to_writer_pretty(&mut out, &labels)?;
            writeln!(out)?;
        }
    }
    Ok(0)
}
