//! Dataset readers and the data root.
//!
//! The data root defaults to `../shared/datasets` relative to the repository root; it can be set with
//! the `NEUROSYM_DATA` environment variable or a command-line flag (`--data-root`). Nothing is copied
//! into the repository.

pub mod eth_ucy;
pub mod jrdb;

use std::path::{Path, PathBuf};

pub use eth_ucy::{EthUcyScene, Row, Split, read_eth_ucy};
pub use jrdb::{CAFE_OBJECTS, JRDB_CAFE_FILE, JrdbRow, StaticObject, read_jrdb};

/// Name of the environment variable that overrides the data root.
pub const DATA_ENV: &str = "NEUROSYM_DATA";

/// The data root used when nothing else is given: `../shared/datasets` relative to the current
/// directory (the repository root when run from there).
pub const DEFAULT_DATA_ROOT: &str = "../shared/datasets";

/// Resolves the data root: the explicit flag, else `NEUROSYM_DATA`, else `../shared/datasets`
/// relative to the current directory, else the same path relative to this source tree's repository
/// root (so `cargo test` and binaries started from a crate directory still find the data).
pub fn data_root(flag: Option<&Path>) -> PathBuf {
    if let Some(p) = flag {
        return p.to_path_buf();
    }
    if let Some(p) = std::env::var_os(DATA_ENV).filter(|v| !v.is_empty()) {
        return PathBuf::from(p);
    }
    let cwd_relative = PathBuf::from(DEFAULT_DATA_ROOT);
    if cwd_relative.is_dir() {
        return cwd_relative;
    }
    let repo_relative = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(DEFAULT_DATA_ROOT);
    if repo_relative.is_dir() {
        return repo_relative;
    }
    cwd_relative
}

/// Parses one numeric field, naming the file, the line and the column on failure.
pub(crate) fn parse_number(
    field: &str,
    path: &Path,
    line: usize,
    column: &str,
) -> crate::Result<f64> {
    let v: f64 = field.trim().parse().map_err(|_| crate::Error::Parse {
        path: path.to_path_buf(),
        line,
        message: format!("column {column}: {field:?} is not a number"),
    })?;
    if !v.is_finite() {
        return Err(crate::Error::Parse {
            path: path.to_path_buf(),
            line,
            message: format!("column {column}: {field:?} is not finite"),
        });
    }
    Ok(v)
}

/// Parses an integer id that may be written as a float (`780.0`), refusing fractions.
pub(crate) fn parse_id(field: &str, path: &Path, line: usize, column: &str) -> crate::Result<i64> {
    let v = parse_number(field, path, line, column)?;
    if v.fract() != 0.0 || v.abs() > 9.0e15 {
        return Err(crate::Error::Parse {
            path: path.to_path_buf(),
            line,
            message: format!("column {column}: {field:?} is not an integer id"),
        });
    }
    Ok(v as i64)
}

/// Reads a whole file to a string, with the path in the error.
pub(crate) fn read_text(path: &Path) -> crate::Result<String> {
    std::fs::read_to_string(path).map_err(|source| crate::Error::Io {
        path: path.to_path_buf(),
        source,
    })
}

#[cfg(test)]
pub(crate) fn test_data_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/datasets")
}
