//! The multi-call binary, started by the names the container image gives it: `neurosym` is the
//! CLI, `neurosym-server` the server, each with its own flags, output and exit codes.

#![cfg(unix)]
use std::path::PathBuf;
use std::process::{Command, Output};

/// A folder holding `neurosym` and `neurosym-server`, symlinks to the built binary (as in the
/// image, where `neurosym` links to the binary installed as `neurosym-server`); removed on drop.
struct Names(PathBuf);

impl Names {
    fn new(test: &str) -> std::io::Result<Self> {
        let dir =
            std::env::temp_dir().join(format!("neurosym-bundle-{test}-{}", std::process::id()));
        std::fs::create_dir_all(&dir)?;
        for name in ["neurosym", "neurosym-server"] {
            let link = dir.join(name);
            let _ = std::fs::remove_file(&link);
            std::os::unix::fs::symlink(env!("CARGO_BIN_EXE_neurosym-bundle"), &link)?;
        }
        Ok(Self(dir))
    }

    fn run(&self, name: &str, args: &[&str]) -> std::io::Result<Output> {
        Command::new(self.0.join(name)).args(args).output()
    }
}

impl Drop for Names {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn stdout(out: &Output) -> String {
    String::from_utf8_lossy(&out.stdout).into_owned()
}

#[test]
fn each_name_reports_its_own_program() -> std::io::Result<()> {
    let names = Names::new("version")?;
    let version = env!("CARGO_PKG_VERSION");
    for name in ["neurosym", "neurosym-server"] {
        let out = names.run(name, &["--version"])?;
        assert!(out.status.success(), "{name} --version: {out:?}");
        assert_eq!(stdout(&out).trim(), format!("{name} {version}"));
    }
    Ok(())
}

#[test]
fn neurosym_runs_the_cli() -> std::io::Result<()> {
    let names = Names::new("cli")?;
    let out = names.run("neurosym", &["cnd", "--calculus", "c", "--format", "json"])?;
    assert!(out.status.success(), "{out:?}");
    // QTC_C's neighbourhood: 81 states, each with its neighbours, count and alpha.
    let cnd = stdout(&out);
    assert_eq!(cnd.matches("\"alpha\"").count(), 81, "{cnd}");
    // A server flag is not a CLI command: usage error, exit 2.
    let out = names.run("neurosym", &["--workers", "1"])?;
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    Ok(())
}

#[test]
fn neurosym_server_runs_the_server() -> std::io::Result<()> {
    let names = Names::new("server")?;
    // No replica listens on port 1: the probe's "no answer" exit code.
    let out = names.run(
        "neurosym-server",
        &["probe", "--addr", "127.0.0.1:1", "--timeout-ms", "200"],
    )?;
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    // A CLI command is not a server flag: usage error.
    let out = names.run("neurosym-server", &["cnd", "--calculus", "c"])?;
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    Ok(())
}
