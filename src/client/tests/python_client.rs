//! The Python planner client (`examples/python/planner_client.py`, eclipse-zenoh from PyPI)
//! against the real server, in process, over loopback.
//!
//! The test installs the pinned package (`examples/python/requirements.txt`) with
//! `pip install --user` when `import zenoh` fails; if that is impossible (no network, no pip)
//! it fails with a message saying so, rather than passing without having run the client.

#![allow(clippy::unwrap_used)]

mod support;

use std::process::Output;

use anyhow::{Context, bail};
use support::{repo_root, run_command, start_cv_server};

const PYTHON: &str = "python3";

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// The `eclipse-zenoh==X` line of the example's requirements.
fn pinned_requirement() -> anyhow::Result<String> {
    let path = repo_root().join("examples/python/requirements.txt");
    let text =
        std::fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
    text.lines()
        .map(str::trim)
        .find(|l| l.starts_with("eclipse-zenoh=="))
        .map(str::to_owned)
        .with_context(|| format!("no eclipse-zenoh== pin in {}", path.display()))
}

async fn python(args: &[&str]) -> anyhow::Result<Output> {
    run_command(PYTHON, args.iter().map(|s| s.to_string()).collect())
        .await
        .with_context(|| format!("running {PYTHON} (is Python 3 installed?)"))
}

/// Makes `import zenoh` work, installing the pinned release if needed.
async fn ensure_zenoh_module() -> anyhow::Result<()> {
    if python(&["-c", "import zenoh"]).await?.status.success() {
        return Ok(());
    }
    let requirement = pinned_requirement()?;
    let install = python(&["-m", "pip", "install", "--user", "--quiet", &requirement]).await?;
    if !install.status.success() {
        bail!(
            "the Python zenoh module is missing and `{PYTHON} -m pip install --user {requirement}` \
             failed (no network?); install it first. pip said:\n{}",
            text(&install.stderr)
        );
    }
    let check = python(&["-c", "import zenoh"]).await?;
    if !check.status.success() {
        bail!(
            "{requirement} installed but `import zenoh` still fails:\n{}",
            text(&check.stderr)
        );
    }
    Ok(())
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn python_client_gets_a_forecast_from_the_server() -> anyhow::Result<()> {
    ensure_zenoh_module().await?;
    let server = start_cv_server().await?;
    let script = repo_root().join("examples/python/planner_client.py");
    let script = script.to_string_lossy().into_owned();
    let connect = ["--connect", &server.endpoint, "--no-multicast-scouting"];
    let mut args = vec![
        script.as_str(),
        "--scene",
        "examples/scene-crossing.json",
        "--model",
        "cv",
        "--format",
        "json",
    ];
    args.extend(connect);
    let out = python(&args).await?;
    assert!(
        out.status.success(),
        "planner_client failed:\n{}",
        text(&out.stderr)
    );
    let forecast: serde_json::Value = serde_json::from_slice(&out.stdout)
        .with_context(|| format!("not JSON:\n{}", text(&out.stdout)))?;
    assert_eq!(forecast["request_id"], "crossing-1");
    assert_eq!(forecast["model"]["name"], "cv");
    let agents = forecast["agents"].as_array().unwrap();
    assert_eq!(agents.len(), 4);
    for agent in agents {
        let samples = agent["samples"].as_array().unwrap();
        assert_eq!(samples.len(), 20);
        assert!(
            samples
                .iter()
                .all(|s| s.as_array().map(Vec::len) == Some(12))
        );
    }
    // The default summary format with modes, and a server error reply as exit code 1.
    let mut args = vec![
        script.as_str(),
        "--scene",
        "examples/scene-cafe.json",
        "--modes",
        "3",
        "--draws",
        "40",
    ];
    args.extend(connect);
    let out = python(&args).await?;
    assert!(out.status.success(), "{}", text(&out.stderr));
    let summary = text(&out.stdout);
    assert!(
        summary.contains("customer-leaving: 20 samples"),
        "{summary}"
    );
    assert!(summary.contains("    mode 1: confidence "), "{summary}");
    let mut args = vec![script.as_str(), "--model", "nosuch"];
    args.extend(connect);
    let out = python(&args).await?;
    assert_eq!(out.status.code(), Some(1), "{}", text(&out.stderr));
    assert!(
        text(&out.stderr).contains("unknown_model"),
        "{}",
        text(&out.stderr)
    );
    server.stop().await
}

/// The Python client's backoff, against a fake session that answers `overloaded` then a
/// forecast: delays within their bounds, retries until the forecast, each attempt with the
/// time left as `deadline_ms`, and no wait past the deadline.
const BACKOFF_CHECK: &str = r#"
import json, random, sys
sys.path.insert(0, sys.argv[1])
import planner_client as p

d = p.backoff_delays(0.01, 0.08, random.Random(1))
for n in range(6):
    base = min(0.01 * 2 ** n, 0.08)
    x = next(d)
    assert base <= x < 2 * base, (n, x)

class Payload:
    def __init__(self, b): self.b = b
    def to_bytes(self): return self.b

class Sample:
    def __init__(self, b): self.payload = Payload(b)

class Err:
    encoding = "application/json"
    def __init__(self, code):
        self.payload = Payload(json.dumps({"code": code, "message": "m"}).encode())

class Reply:
    def __init__(self, ok=None, err=None): self.ok, self.err = ok, err

class Session:
    def __init__(self, codes): self.codes, self.sent = codes, []
    def get(self, key, payload, **kw):
        self.sent.append(json.loads(payload)["options"]["deadline_ms"])
        code = self.codes.pop(0)
        if code == "ok":
            return [Reply(ok=Sample(b'{"f": 1}'))]
        return [Reply(err=Err(code))]

s = Session(["overloaded", "overloaded", "ok"])
assert p.predict(s, {"options": {}}, timeout=2.0, delays=iter([0.001] * 5)) == {"f": 1}
assert len(s.sent) == 3 and all(0 < ms <= 2000 for ms in s.sent), s.sent
assert s.sent[0] >= s.sent[2], s.sent

s = Session(["overloaded"] * 10)
try:
    p.predict(s, {}, timeout=0.05, delays=iter([0.03] * 10))
    raise SystemExit("overloaded was not raised")
except p.ServerError as e:
    assert e.code == "overloaded"
assert len(s.sent) == 2, s.sent  # one 30 ms wait fits in 50 ms, a second does not

s = Session(["bad_request", "ok"])
try:
    p.predict(s, {}, timeout=1.0)
    raise SystemExit("bad_request was retried")
except p.ServerError as e:
    assert e.code == "bad_request" and len(s.sent) == 1
print("backoff ok")
"#;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn python_client_backs_off_on_overloaded_within_its_deadline() -> anyhow::Result<()> {
    ensure_zenoh_module().await?;
    let dir = repo_root().join("examples/python");
    let out = python(&["-c", BACKOFF_CHECK, &dir.to_string_lossy()]).await?;
    assert!(
        out.status.success() && text(&out.stdout).contains("backoff ok"),
        "stdout:\n{}\nstderr:\n{}",
        text(&out.stdout),
        text(&out.stderr)
    );
    Ok(())
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn python_stream_client_prints_a_forecast_per_frame() -> anyhow::Result<()> {
    ensure_zenoh_module().await?;
    let server = start_cv_server().await?;
    let script = repo_root().join("examples/python/stream_client.py");
    let script = script.to_string_lossy().into_owned();
    let args = [
        script.as_str(),
        "--model",
        "cv",
        "--frames",
        "6",
        "--rate",
        "10",
        "--seed",
        "3",
        "--connect",
        &server.endpoint,
        "--no-multicast-scouting",
    ];
    let out = python(&args).await?;
    assert!(
        out.status.success(),
        "stream_client failed:\n{}{}",
        text(&out.stdout),
        text(&out.stderr)
    );
    let stdout = text(&out.stdout);
    let lines: Vec<&str> = stdout.lines().collect();
    assert_eq!(lines.len(), 6, "{stdout}");
    for (seq, line) in lines.iter().enumerate() {
        assert!(
            line.starts_with(&format!("forecast python-demo/{seq} at")),
            "{line}"
        );
        assert!(
            line.contains("east -> (") && line.contains("north -> ("),
            "{line}"
        );
    }
    let mut args = args.to_vec();
    args[2] = "nosuch";
    let out = python(&args).await?;
    assert_eq!(out.status.code(), Some(1), "{}", text(&out.stdout));
    assert!(
        text(&out.stdout).contains("unknown_model"),
        "{}",
        text(&out.stdout)
    );
    server.stop().await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn python_label_client_prints_the_pairs_of_an_agent() -> anyhow::Result<()> {
    ensure_zenoh_module().await?;
    let server = start_cv_server().await?;
    let script = repo_root().join("examples/python/label_client.py");
    let script = script.to_string_lossy().into_owned();
    let connect = ["--connect", &server.endpoint, "--no-multicast-scouting"];
    let mut args = vec![
        script.as_str(),
        "--scene",
        "examples/scene-crossing.json",
        "--calculus",
        "b",
        "--ids",
        "ped-east",
    ];
    args.extend(connect);
    let out = python(&args).await?;
    assert!(out.status.success(), "{}", text(&out.stderr));
    let stdout = text(&out.stdout);
    let lines: Vec<&str> = stdout.lines().collect();
    assert!(lines[0].starts_with("QTC_B threshold"), "{stdout}");
    // 4 agents: ped-east with each of the 3 others, both ways.
    assert_eq!(lines.len(), 1 + 6, "{stdout}");
    assert!(
        lines[1..].iter().all(|l| l.contains("ped-east")),
        "{stdout}"
    );
    let mut args = vec![script.as_str(), "--threshold", "-1"];
    args.extend(connect);
    let out = python(&args).await?;
    assert_eq!(out.status.code(), Some(1), "{}", text(&out.stderr));
    assert!(
        text(&out.stderr).contains("bad_request"),
        "{}",
        text(&out.stderr)
    );
    server.stop().await
}
