//! Records the source revision the trainer binary is built from (`git describe --always --dirty`),
//! so a model file's manifest names the code that trained it, not whatever is checked out when
//! the binary runs. `unknown` outside a git checkout.

use std::process::Command;

fn main() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let git_dir = root.join(".git");
    // Rebuild when HEAD moves or the index changes (a commit, a checkout, staged edits).
    for f in ["HEAD", "index"] {
        println!("cargo:rerun-if-changed={}", git_dir.join(f).display());
    }
    let rev = Command::new("git")
        .arg("-C")
        .arg(&root)
        .args(["describe", "--always", "--dirty"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .and_then(|o| String::from_utf8(o.stdout).ok())
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "unknown".into());
    println!("cargo:rustc-env=NEUROSYM_SOURCE_REVISION={rev}");
}
