//! The data root's files against `data/SHA256SUMS`: every listed file present with its sha256, and
//! every data file listed (so a file added without its sum fails too).

use std::collections::BTreeSet;
use std::path::Path;

use anyhow::{Context, bail};
use neurosym_core::dataset::{DATA_SUMS_FILE, data_root};

/// Files of a data root that are not data: the index itself and its prose.
const NOT_DATA: [&str; 2] = [DATA_SUMS_FILE, "README.md"];

fn sha256_hex(bytes: &[u8]) -> String {
    ring::digest::digest(&ring::digest::SHA256, bytes)
        .as_ref()
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// Every file under `dir`, as a `/`-separated path relative to `root`.
fn files_below(root: &Path, dir: &Path, out: &mut BTreeSet<String>) -> anyhow::Result<()> {
    for entry in std::fs::read_dir(dir).with_context(|| format!("listing {}", dir.display()))? {
        let path = entry?.path();
        if path.is_dir() {
            files_below(root, &path, out)?;
        } else {
            let rel = path.strip_prefix(root)?.components();
            let rel: Vec<_> = rel.map(|c| c.as_os_str().to_string_lossy()).collect();
            out.insert(rel.join("/"));
        }
    }
    Ok(())
}

#[test]
fn every_data_file_matches_its_sha256() -> anyhow::Result<()> {
    let root = data_root(None);
    let sums_path = root.join(DATA_SUMS_FILE);
    let sums = std::fs::read_to_string(&sums_path)
        .with_context(|| format!("reading {}", sums_path.display()))?;
    let mut listed = BTreeSet::new();
    let mut wrong = Vec::new();
    for (n, line) in sums.lines().enumerate() {
        let Some((want, name)) = line.split_once("  ") else {
            bail!("{}:{}: not `<sha256>  <path>`", sums_path.display(), n + 1);
        };
        let path = root.join(name);
        let bytes = std::fs::read(&path).with_context(|| format!("reading {}", path.display()))?;
        let got = sha256_hex(&bytes);
        if got != want {
            wrong.push(format!("{name}: sha256 {got}, SHA256SUMS says {want}"));
        }
        listed.insert(name.to_string());
    }
    let mut present = BTreeSet::new();
    files_below(&root, &root, &mut present)?;
    let unlisted: Vec<_> = present
        .iter()
        .filter(|f| !NOT_DATA.contains(&f.as_str()) && !listed.contains(*f))
        .collect();
    assert!(wrong.is_empty(), "changed data files: {wrong:#?}");
    assert!(
        unlisted.is_empty(),
        "data files missing from {}: {unlisted:?}",
        sums_path.display()
    );
    assert!(listed.len() >= 99, "only {} files listed", listed.len());
    Ok(())
}

#[test]
fn sha256_of_known_inputs() {
    assert_eq!(
        sha256_hex(b""),
        "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855"
    );
    assert_eq!(
        sha256_hex(b"abc"),
        "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
    );
}
