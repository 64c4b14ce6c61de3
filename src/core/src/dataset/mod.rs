//! Dataset readers and the data root.
//!
//! The data root is the repository's `data/` folder (ETH/UCY, the JRDB café, SGAN's released
//! weights and golden vectors, the QTC reference table; see `data/README.md`). It is found by
//! walking up from the current directory, so any directory inside the checkout works; the
//! `NEUROSYM_DATA` environment variable or a command-line flag (`--data-root`) overrides it.

pub mod eth_ucy;
pub mod jrdb;

use std::path::{Path, PathBuf};

pub use eth_ucy::{EthUcyScene, Row, Split, read_eth_ucy};
pub use jrdb::{CAFE_OBJECTS, JRDB_CAFE_FILE, JrdbRow, StaticObject, read_jrdb};

/// Name of the environment variable that overrides the data root.
pub const DATA_ENV: &str = "NEUROSYM_DATA";

/// The data root's folder name inside the repository.
pub const DATA_DIR: &str = "data";

/// The file that marks a data root (the sha256 of every data file), looked for when walking up.
pub const DATA_SUMS_FILE: &str = "SHA256SUMS";

/// SGAN's released generators and golden vectors, relative to the data root.
pub const SGAN_RELEASED_DIR: &str = "sgan-released";

/// The QTC_C conceptual-neighbourhood reference table, relative to the data root.
pub const QTC_ALPHA_TABLE: &str = "spec/qtc_c_alpha.csv";

/// Resolves the data root: the explicit flag, else `NEUROSYM_DATA`, else the `data/` folder of
/// the repository that holds the current directory ([`repo_data_root`]), else `data` relative to
/// the current directory (which then fails to read with the path in the error).
pub fn data_root(flag: Option<&Path>) -> PathBuf {
    if let Some(p) = flag {
        return p.to_path_buf();
    }
    if let Some(p) = std::env::var_os(DATA_ENV).filter(|v| !v.is_empty()) {
        return PathBuf::from(p);
    }
    std::env::current_dir()
        .ok()
        .and_then(|cwd| repo_data_root(&cwd))
        .unwrap_or_else(|| PathBuf::from(DATA_DIR))
}

/// The nearest `<dir>/data` holding [`DATA_SUMS_FILE`], for `dir` = `start` and its ancestors.
///
/// Found at run time rather than from the build's source path: an installed binary or a test
/// binary built in another checkout (cargo shares artifacts between checkouts with one target
/// directory) must not read a checkout other than the one it runs in.
pub fn repo_data_root(start: &Path) -> Option<PathBuf> {
    start
        .ancestors()
        .map(|dir| dir.join(DATA_DIR))
        .find(|data| data.join(DATA_SUMS_FILE).is_file())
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
    std::fs::read_to_string(path).map_err(|reason| crate::Error::Io {
        path: path.to_path_buf(),
        reason,
    })
}

/// The data root of this crate's tests: [`data_root`] without a flag (`NEUROSYM_DATA`, else the
/// checkout's `data/`; cargo runs tests in the crate directory).
#[cfg(test)]
pub(crate) fn test_data_root() -> PathBuf {
    data_root(None)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn repo_data_root_is_found_from_any_directory_inside_the_checkout() {
        let dir = tempfile::tempdir().expect("temp dir");
        let data = dir.path().join(DATA_DIR);
        std::fs::create_dir_all(data.join("eth_ucy")).expect("data dir");
        std::fs::write(data.join(DATA_SUMS_FILE), "").expect("sums file");
        let deep = dir.path().join("src/core/src");
        std::fs::create_dir_all(&deep).expect("deep dir");
        assert_eq!(repo_data_root(&deep), Some(data.clone()));
        assert_eq!(repo_data_root(dir.path()), Some(data.clone()));
        // Inside data/ itself there is no data/data.
        assert_eq!(repo_data_root(&data.join("eth_ucy")), Some(data));
    }

    #[test]
    fn repo_data_root_needs_the_sums_file() {
        let dir = tempfile::tempdir().expect("temp dir");
        std::fs::create_dir_all(dir.path().join(DATA_DIR)).expect("data dir");
        let found = repo_data_root(dir.path());
        // An ancestor of the temp dir may be a checkout; never this unmarked data/.
        assert_ne!(found, Some(dir.path().join(DATA_DIR)));
    }

    #[test]
    fn explicit_flag_wins() {
        assert_eq!(
            data_root(Some(Path::new("/elsewhere"))),
            PathBuf::from("/elsewhere")
        );
    }
}
