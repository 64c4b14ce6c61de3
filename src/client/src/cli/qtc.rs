//! `neurosym qtc`: JSON Lines of track pairs on the input, one JSON line of QTC states per pair.
//!
//! Input line: `{"id": <any>, "k": [[x, y], ...], "l": [[x, y], ...]}` (same length, ≥ 2
//! samples, finite numbers; other fields are ignored). Output line:
//! `{"id": <echoed>, "states": ["-0+0", ...], "degenerate": [raw step indices]}`, or
//! `{"id": <id or null>, "error": "..."}` for a malformed line. Blank lines are skipped.

use std::io::{BufRead, Write};

use anyhow::Context;
use clap::Args;
use neurosym_core::qtc::{
    Calculus, DEFAULT_ANGLE_THRESHOLD, DEFAULT_BC_DISTANCE, DEFAULT_THRESHOLD, Q12Rule, QtcConfig,
    qtc_sequence,
};
use serde::Serialize;
use serde_json::Value;

/// Arguments of `neurosym qtc`.
#[derive(Debug, Clone, Args)]
pub struct QtcArgs {
    /// QTC variant.
    #[arg(long, value_enum)]
    pub calculus: Calculus,
    /// Threshold q in metres per step: a projected or lateral displacement (and, for QTC_C2, a
    /// speed difference) must exceed q strictly to count as non-zero.
    #[arg(long, default_value_t = DEFAULT_THRESHOLD, allow_negative_numbers = true)]
    pub threshold: f64,
    /// QTC_BC: use QTC_C when the agents' current distance is at most this many metres.
    #[arg(long, default_value_t = DEFAULT_BC_DISTANCE, allow_negative_numbers = true)]
    pub bc_distance: f64,
    /// QTC_C2: angular threshold of q6 in radians.
    #[arg(long, default_value_t = DEFAULT_ANGLE_THRESHOLD, allow_negative_numbers = true)]
    pub angle_threshold: f64,
    /// Insert one intermediate state between consecutive states that are not neighbours.
    #[arg(long)]
    pub validate: bool,
    /// Merge consecutive equal states (applied before --validate).
    #[arg(long)]
    pub collapse: bool,
    /// Rule for q1 and q2.
    #[arg(long = "q12", value_enum, default_value_t = Q12Rule::Projection)]
    pub q12: Q12Rule,
}

impl QtcArgs {
    /// The QTC configuration these arguments select.
    pub fn config(&self) -> QtcConfig {
        QtcConfig {
            calculus: self.calculus,
            threshold: self.threshold,
            q12_rule: self.q12,
            bc_distance: self.bc_distance,
            angle_threshold: self.angle_threshold,
            collapse: self.collapse,
            validate: self.validate,
            ..QtcConfig::default()
        }
    }
}

/// One successful output line.
#[derive(Serialize)]
struct StatesLine<'a> {
    id: &'a Value,
    states: Vec<String>,
    degenerate: Vec<usize>,
}

/// One failed output line.
#[derive(Serialize)]
struct ErrorLine<'a> {
    id: &'a Value,
    error: String,
}

/// Runs `neurosym qtc` over `input`, writing one line per non-blank input line to `output`.
///
/// Returns exit code 0 if every line succeeded, 1 if some line got an error line. `Err` only
/// for an invalid configuration or an I/O failure.
pub fn run(args: &QtcArgs, mut input: impl BufRead, mut output: impl Write) -> anyhow::Result<u8> {
    let cfg = args.config();
    cfg.validate().context("invalid QTC options")?;
    let mut failed = false;
    let mut buf = Vec::new();
    let mut line_no = 0usize;
    loop {
        buf.clear();
        if input.read_until(b'\n', &mut buf).context("reading input")? == 0 {
            break;
        }
        line_no += 1;
        let out = match std::str::from_utf8(&buf) {
            Ok(line) if line.trim().is_empty() => continue,
            Ok(line) => answer(line, &cfg),
            Err(_) => Err((Value::Null, "line is not valid UTF-8".to_owned())),
        };
        let text = match out {
            Ok(text) => text,
            Err((id, error)) => {
                failed = true;
                serde_json::to_string(&ErrorLine { id: &id, error })?
            }
        };
        writeln!(output, "{text}").with_context(|| format!("writing output line {line_no}"))?;
    }
    output.flush().context("flushing output")?;
    Ok(u8::from(failed))
}

/// The output line for one input line, or its id and error message.
fn answer(line: &str, cfg: &QtcConfig) -> Result<String, (Value, String)> {
    let value: Value =
        serde_json::from_str(line).map_err(|e| (Value::Null, format!("invalid JSON: {e}")))?;
    let Value::Object(mut obj) = value else {
        return Err((
            Value::Null,
            "expected a JSON object with fields k and l".to_owned(),
        ));
    };
    let id = obj.remove("id").unwrap_or(Value::Null);
    let (k, l) = match (track(&mut obj, "k"), track(&mut obj, "l")) {
        (Ok(k), Ok(l)) => (k, l),
        (Err(e), _) | (_, Err(e)) => return Err((id, e)),
    };
    let seq = match qtc_sequence(&k, &l, cfg) {
        Ok(seq) => seq,
        Err(e) => return Err((id, e.to_string())),
    };
    let states = seq.states.iter().map(|s| s.to_string()).collect();
    serde_json::to_string(&StatesLine {
        id: &id,
        states,
        degenerate: seq.degenerate,
    })
    .map_err(|e| (id.clone(), format!("encoding output: {e}")))
}

/// Field `name` as a track of `[x, y]` points.
fn track(obj: &mut serde_json::Map<String, Value>, name: &str) -> Result<Vec<[f64; 2]>, String> {
    let value = obj
        .remove(name)
        .ok_or_else(|| format!("missing field \"{name}\""))?;
    serde_json::from_value(value)
        .map_err(|e| format!("field \"{name}\" must be an array of [x, y] number pairs: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        args: QtcArgs,
    }

    fn args(extra: &[&str]) -> anyhow::Result<QtcArgs> {
        let argv = ["qtc"].iter().chain(extra.iter());
        Ok(Cli::try_parse_from(argv)?.args)
    }

    fn run_lines(extra: &[&str], input: &str) -> anyhow::Result<(u8, Vec<Value>)> {
        let mut out = Vec::new();
        let code = run(&args(extra)?, input.as_bytes(), &mut out)?;
        let lines = String::from_utf8(out)?
            .lines()
            .map(serde_json::from_str)
            .collect::<Result<Vec<Value>, _>>()?;
        Ok((code, lines))
    }

    const HEAD_ON: &str =
        r#"{"id": "a", "k": [[0,0],[1,0],[2,0],[3,0]], "l": [[4,0.5],[3,0.5],[2,0.5],[1,0.5]]}"#;

    #[test]
    fn good_lines_give_states() -> anyhow::Result<()> {
        let input =
            format!("{HEAD_ON}\n\n{{\"id\": 7, \"k\": [[2,2],[2,2]], \"l\": [[2,2],[3,2]]}}\n");
        let (code, lines) = run_lines(&["--calculus", "c"], &input)?;
        assert_eq!(code, 0);
        assert_eq!(lines.len(), 2, "blank line skipped");
        assert_eq!(
            lines[0],
            serde_json::json!({"id": "a", "states": ["--++", "--++", "00++"], "degenerate": []})
        );
        assert_eq!(
            lines[1],
            serde_json::json!({"id": 7, "states": ["0000"], "degenerate": [0]})
        );
        Ok(())
    }

    #[test]
    fn options_reach_the_labeller() -> anyhow::Result<()> {
        let (_, lines) = run_lines(&["--calculus", "c", "--collapse"], HEAD_ON)?;
        assert_eq!(lines[0]["states"], serde_json::json!(["--++", "00++"]));
        let (_, lines) = run_lines(&["--calculus", "b"], HEAD_ON)?;
        assert_eq!(lines[0]["states"], serde_json::json!(["--", "--", "00"]));
        // QTC_BC: now distances |(1,0)-(3,.5)| ≈ 2.06 > 1.22 (QTC_B), then 0.5 (QTC_C), then
        // |(3,0)-(1,.5)| ≈ 2.06 (QTC_B again).
        let (_, lines) = run_lines(&["--calculus", "bc"], HEAD_ON)?;
        assert_eq!(lines[0]["states"], serde_json::json!(["--", "--++", "00"]));
        let (_, lines) = run_lines(&["--calculus", "c", "--threshold", "0.2"], HEAD_ON)?;
        // Lateral displacement 0.5 / |d| ≤ 0.2 iff |d| ≥ 2.5: true at step 0 (|d| ≈ 4.03), so q3
        // q4 are 0 there; not at step 1 (|d| ≈ 2.06).
        assert_eq!(
            lines[0]["states"],
            serde_json::json!(["--00", "--++", "00++"])
        );
        let (_, lines) = run_lines(
            &["--calculus", "c", "--q12", "distance", "--validate"],
            r#"{"id":1,"k":[[0,0],[0,1]],"l":[[1,0],[1,0]]}"#,
        )?;
        assert_eq!(lines[0]["states"], serde_json::json!(["+0-0"]));
        Ok(())
    }

    #[test]
    fn malformed_lines_get_error_lines_and_processing_continues() -> anyhow::Result<()> {
        let input = [
            "not json",
            r#"{"id": 1, "l": [[0,0],[1,0]]}"#,
            r#"{"id": 2, "k": [[0,0],[1,0]], "l": [[0,0]]}"#,
            r#"{"id": 3, "k": [[0,0]], "l": [[1,0]]}"#,
            r#"{"id": 4, "k": [[0,0],["x",0]], "l": [[1,0],[1,0]]}"#,
            r#"{"id": 5, "k": [[0,0],[1e999,0]], "l": [[1,0],[1,0]]}"#,
            r#"[1, 2]"#,
            r#"{"id": 6, "k": [[0,0],[1,0,2]], "l": [[5,0],[5,0]]}"#,
            HEAD_ON,
        ]
        .join("\n");
        let (code, lines) = run_lines(&["--calculus", "c"], &input)?;
        assert_eq!(code, 1);
        assert_eq!(lines.len(), 9);
        let ids: Vec<&Value> = lines.iter().map(|l| &l["id"]).collect();
        assert_eq!(ids[0], &Value::Null);
        assert_eq!(
            ids[1..6],
            [
                &serde_json::json!(1),
                &2.into(),
                &3.into(),
                &4.into(),
                &Value::Null
            ]
        );
        for (i, line) in lines[..8].iter().enumerate() {
            let msg = line["error"].as_str().unwrap_or_default();
            assert!(!msg.is_empty(), "line {i}: {line}");
            assert!(line.get("states").is_none());
        }
        assert!(
            lines[1]["error"]
                .as_str()
                .is_some_and(|m| m.contains("missing field \"k\""))
        );
        assert!(
            lines[2]["error"]
                .as_str()
                .is_some_and(|m| m.contains("different lengths"))
        );
        assert!(
            lines[3]["error"]
                .as_str()
                .is_some_and(|m| m.contains("at least 2 samples"))
        );
        assert_eq!(
            lines[8]["states"],
            serde_json::json!(["--++", "--++", "00++"])
        );
        Ok(())
    }

    #[test]
    fn invalid_options_are_an_error() -> anyhow::Result<()> {
        let bad = args(&["--calculus", "c", "--threshold", "-1"])?;
        assert!(run(&bad, HEAD_ON.as_bytes(), Vec::new()).is_err());
        assert!(args(&["--calculus", "d"]).is_err());
        assert!(args(&[]).is_err(), "--calculus is required");
        assert_eq!(args(&["--calculus", "qtc_c2"])?.calculus, Calculus::C2);
        Ok(())
    }

    #[test]
    fn invalid_utf8_line_is_an_error_line() -> anyhow::Result<()> {
        let mut input = b"\xff\xfe\n".to_vec();
        input.extend_from_slice(HEAD_ON.as_bytes());
        let mut out = Vec::new();
        let code = run(&args(&["--calculus", "c"])?, input.as_slice(), &mut out)?;
        assert_eq!(code, 1);
        let text = String::from_utf8(out)?;
        assert_eq!(text.lines().count(), 2);
        assert!(
            text.starts_with(r#"{"id":null,"error":"line is not valid UTF-8"}"#),
            "{text}"
        );
        Ok(())
    }
}
