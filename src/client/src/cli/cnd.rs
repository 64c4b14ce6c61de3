//! `neurosym cnd`: the conceptual neighbourhood and alpha of a calculus, as JSON or CSV.
//!
//! States are listed in the calculus's index order: lexicographic over `-` < `0` < `+`; for
//! QTC_BC the 81 QTC_C states first, then the 9 QTC_B states. JSON:
//! `{"<state>": {"neighbours": [...], "count": n, "alpha": a}, ...}`, one state per line, keys in
//! that order, neighbours in that order too. CSV: `state,count,alpha` with alpha to 6 decimals.

use std::io::Write;

use anyhow::Context;
use clap::{Args, ValueEnum};
use neurosym_core::qtc::{Calculus, Cnd, CndRule};
use serde::Serialize;

/// `--format` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FormatArg {
    /// One JSON object keyed by state.
    Json,
    /// `state,count,alpha` lines.
    Csv,
}

/// Arguments of `neurosym cnd`.
#[derive(Debug, Clone, Args)]
pub struct CndArgs {
    /// QTC variant.
    #[arg(long, value_enum)]
    pub calculus: Calculus,
    /// Rules that generate the neighbourhood.
    #[arg(long, value_enum, default_value_t = CndRule::Dominance)]
    pub rule: CndRule,
    /// Output format.
    #[arg(long, value_enum)]
    pub format: FormatArg,
}

/// One JSON entry (field order as written).
#[derive(Serialize)]
struct Entry {
    neighbours: Vec<String>,
    count: usize,
    alpha: f64,
}

/// Writes the CND selected by `args` to `output`; returns exit code 0. `Err` on I/O failure.
pub fn run(args: &CndArgs, mut output: impl Write) -> anyhow::Result<u8> {
    let calculus = args.calculus;
    let cnd = Cnd::new(calculus, args.rule);
    let name = |i: u16| calculus.state(i).map(|s| s.to_string()).unwrap_or_default();
    match args.format {
        FormatArg::Json => {
            writeln!(output, "{{")?;
            for (i, state) in calculus.states().enumerate() {
                let i = i as u16;
                let entry = Entry {
                    neighbours: cnd.neighbours(i).iter().map(|&j| name(j)).collect(),
                    count: cnd.count(i),
                    alpha: cnd.alpha(i),
                };
                let sep = if usize::from(i) + 1 < cnd.n_states() {
                    ","
                } else {
                    ""
                };
                let key = serde_json::to_string(&state.to_string())?;
                writeln!(output, "  {key}: {}{sep}", serde_json::to_string(&entry)?)?;
            }
            writeln!(output, "}}")?;
        }
        FormatArg::Csv => {
            writeln!(output, "state,count,alpha")?;
            for (i, state) in calculus.states().enumerate() {
                let i = i as u16;
                writeln!(output, "{state},{},{:.6}", cnd.count(i), cnd.alpha(i))?;
            }
        }
    }
    output.flush().context("flushing output")?;
    Ok(0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::Value;

    fn output(calculus: Calculus, rule: CndRule, format: FormatArg) -> anyhow::Result<String> {
        let mut out = Vec::new();
        assert_eq!(
            run(
                &CndArgs {
                    calculus,
                    rule,
                    format
                },
                &mut out
            )?,
            0
        );
        Ok(String::from_utf8(out)?)
    }

    /// The JSON object's keys in the order written (serde_json's Map would sort them).
    fn keys_in_order(text: &str) -> Vec<String> {
        text.lines()
            .filter_map(|l| l.trim_start().strip_prefix('"'))
            .filter_map(|l| l.split('"').next().map(str::to_owned))
            .collect()
    }

    #[test]
    fn json_has_every_state_in_order() -> anyhow::Result<()> {
        let text = output(Calculus::C, CndRule::Dominance, FormatArg::Json)?;
        let value: Value = serde_json::from_str(&text)?;
        let obj = value
            .as_object()
            .ok_or_else(|| anyhow::anyhow!("not an object"))?;
        assert_eq!(obj.len(), 81);
        let keys = keys_in_order(&text);
        assert_eq!(keys.len(), 81);
        assert_eq!(
            (keys[0].as_str(), keys[1].as_str(), keys[80].as_str()),
            ("----", "---0", "++++")
        );
        let all_minus = &obj["----"];
        assert_eq!(all_minus["count"], 15);
        assert_eq!(all_minus["neighbours"].as_array().map(Vec::len), Some(15));
        assert!((all_minus["alpha"].as_f64().unwrap_or(0.0) - 1.0 / 15.0).abs() < 1e-12);
        assert_eq!(all_minus["neighbours"][0], "---0");
        let zero = &obj["0000"];
        assert_eq!(zero["count"], 80);
        assert_eq!(zero["neighbours"].as_array().map(Vec::len), Some(80));
        assert!((zero["alpha"].as_f64().unwrap_or(0.0) - 0.0125).abs() < 1e-12);
        // Field order inside an entry is as documented.
        let line = text
            .lines()
            .find(|l| l.contains("\"----\":"))
            .unwrap_or_default();
        assert!(line.contains(r#"{"neighbours":["#) && line.contains(r#"],"count":15,"alpha":"#));
        Ok(())
    }

    #[test]
    fn csv_has_header_and_one_line_per_state() -> anyhow::Result<()> {
        let text = output(Calculus::C, CndRule::Dominance, FormatArg::Csv)?;
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 82);
        assert_eq!(lines[0], "state,count,alpha");
        assert_eq!(lines[1], "----,15,0.066667");
        assert!(lines.contains(&"0000,80,0.012500"));
        assert!(lines.contains(&"-000,27,0.037037"));
        let cont = output(Calculus::C, CndRule::Continuity, FormatArg::Csv)?;
        assert!(cont.lines().any(|l| l == "-000,53,0.018868"));
        Ok(())
    }

    #[test]
    fn other_calculi_shapes() -> anyhow::Result<()> {
        let b: Value =
            serde_json::from_str(&output(Calculus::B, CndRule::Dominance, FormatArg::Json)?)?;
        assert_eq!(b.as_object().map(|o| o.len()), Some(9));
        assert_eq!(b["00"]["count"], 8);
        assert_eq!(b["--"]["count"], 3);
        let bc = output(Calculus::Bc, CndRule::Dominance, FormatArg::Json)?;
        let keys = keys_in_order(&bc);
        assert_eq!(keys.len(), 90);
        assert_eq!((keys[80].as_str(), keys[81].as_str()), ("++++", "--"));
        let bc: Value = serde_json::from_str(&bc)?;
        assert_eq!(bc["----"]["count"], 19);
        let c2 = output(Calculus::C2, CndRule::Dominance, FormatArg::Csv)?;
        assert_eq!(c2.lines().count(), 730);
        assert!(c2.lines().any(|l| l == "------,63,0.015873"));
        assert!(c2.lines().any(|l| l.starts_with("000000,728,")));
        Ok(())
    }
}
