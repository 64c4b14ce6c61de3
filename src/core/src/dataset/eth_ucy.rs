//! ETH/UCY in Social-GAN's text format: `frame ped x y`, whitespace (tab) separated, ids possibly
//! written as floats, leave-one-out splits under `eth_ucy/<scene>/{train,val,test}/*.txt`.

use std::path::{Path, PathBuf};
use std::str::FromStr;

use super::{parse_id, parse_number, read_text};
use crate::{Error, Result};

/// One row of an ETH/UCY file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row {
    /// Frame id (multiples of 10 in the Social-GAN files; 10 frames = 0.4 s).
    pub frame: i64,
    /// Pedestrian id, unique within a file.
    pub ped: i64,
    /// x, metres.
    pub x: f64,
    /// y, metres.
    pub y: f64,
}

/// The five leave-one-out scenes; the name is the held-out test scene.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "lowercase")]
pub enum EthUcyScene {
    /// ETH (`biwi_eth`).
    Eth,
    /// HOTEL (`biwi_hotel`).
    Hotel,
    /// UNIV (`students001`, `students003`).
    Univ,
    /// ZARA1 (`crowds_zara01`).
    Zara1,
    /// ZARA2 (`crowds_zara02`).
    Zara2,
}

impl EthUcyScene {
    /// All five scenes in the customary order.
    pub const ALL: [EthUcyScene; 5] =
        [Self::Eth, Self::Hotel, Self::Univ, Self::Zara1, Self::Zara2];

    /// Lower-case name, as in the directory names.
    pub fn name(self) -> &'static str {
        match self {
            Self::Eth => "eth",
            Self::Hotel => "hotel",
            Self::Univ => "univ",
            Self::Zara1 => "zara1",
            Self::Zara2 => "zara2",
        }
    }

    /// The directory of one split: `<root>/eth_ucy/<scene>/<split>`.
    pub fn split_dir(self, root: &Path, split: Split) -> PathBuf {
        root.join("eth_ucy").join(self.name()).join(split.name())
    }

    /// The `*.txt` files of one split, sorted by file name (univ test: students001, students003).
    pub fn split_files(self, root: &Path, split: Split) -> Result<Vec<PathBuf>> {
        let dir = self.split_dir(root, split);
        let entries = std::fs::read_dir(&dir).map_err(|reason| Error::Io {
            path: dir.clone(),
            reason,
        })?;
        let mut files = Vec::new();
        for entry in entries {
            let entry = entry.map_err(|reason| Error::Io {
                path: dir.clone(),
                reason,
            })?;
            let path = entry.path();
            if path.extension().is_some_and(|e| e == "txt") && path.is_file() {
                files.push(path);
            }
        }
        if files.is_empty() {
            return Err(Error::NoDataFiles { path: dir });
        }
        files.sort();
        Ok(files)
    }
}

impl std::fmt::Display for EthUcyScene {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for EthUcyScene {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        Self::ALL
            .into_iter()
            .find(|sc| sc.name() == s.to_ascii_lowercase())
            .ok_or_else(|| {
                Error::InvalidArgument(format!(
                    "unknown ETH/UCY scene {s:?} (eth, hotel, univ, zara1, zara2)"
                ))
            })
    }
}

/// A split of a leave-one-out scene.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Split {
    /// Training files (the other four scenes, earlier frames).
    Train,
    /// Validation files (the other four scenes, later frames).
    Val,
    /// The held-out scene.
    Test,
}

impl Split {
    /// Directory name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Train => "train",
            Self::Val => "val",
            Self::Test => "test",
        }
    }
}

impl FromStr for Split {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "train" => Ok(Self::Train),
            "val" => Ok(Self::Val),
            "test" => Ok(Self::Test),
            _ => Err(Error::InvalidArgument(format!(
                "unknown split {s:?} (train, val, test)"
            ))),
        }
    }
}

/// Reads one ETH/UCY file. Blank lines are skipped; every other line must have exactly four
/// finite numeric columns, with integral frame and pedestrian ids.
pub fn read_eth_ucy(path: &Path) -> Result<Vec<Row>> {
    parse_eth_ucy(&read_text(path)?, path)
}

/// Parses ETH/UCY text; `path` is only used in error messages.
pub fn parse_eth_ucy(text: &str, path: &Path) -> Result<Vec<Row>> {
    let mut rows = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line_no = i + 1;
        if line.trim().is_empty() {
            continue;
        }
        let fields: Vec<&str> = line.split_whitespace().collect();
        if fields.len() != 4 {
            return Err(Error::Parse {
                path: path.to_path_buf(),
                line: line_no,
                message: format!("expected 4 columns (frame ped x y), found {}", fields.len()),
            });
        }
        rows.push(Row {
            frame: parse_id(fields[0], path, line_no, "frame")?,
            ped: parse_id(fields[1], path, line_no, "ped")?,
            x: parse_number(fields[2], path, line_no, "x")?,
            y: parse_number(fields[3], path, line_no, "y")?,
        });
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dataset::test_data_root;

    fn parse(text: &str) -> Result<Vec<Row>> {
        parse_eth_ucy(text, Path::new("mem.txt"))
    }

    #[test]
    fn parses_float_ids_and_tabs() {
        let rows = parse("0.0\t1.0\t13.4487\t3.9378\n10\t2\t-1.5\t2e-1\n").expect("parses");
        assert_eq!(rows.len(), 2);
        assert_eq!(
            rows[0],
            Row {
                frame: 0,
                ped: 1,
                x: 13.4487,
                y: 3.9378
            }
        );
        assert_eq!(
            rows[1],
            Row {
                frame: 10,
                ped: 2,
                x: -1.5,
                y: 0.2
            }
        );
    }

    #[test]
    fn wrong_column_count_names_file_and_line() {
        let err = parse("0\t1\t2\t3\n0\t1\t2\n")
            .expect_err("must fail")
            .to_string();
        assert!(err.contains("mem.txt:2"), "{err}");
        assert!(err.contains("expected 4 columns"), "{err}");
    }

    #[test]
    fn non_finite_and_non_numeric_are_rejected() {
        let e = parse("0\t1\tnan\t3\n").expect_err("nan").to_string();
        assert!(e.contains("mem.txt:1") && e.contains("not finite"), "{e}");
        let e = parse("0\t1\tinf\t3\n").expect_err("inf").to_string();
        assert!(e.contains("not finite"), "{e}");
        let e = parse("0\tabc\t1\t3\n").expect_err("abc").to_string();
        assert!(
            e.contains("column ped") && e.contains("not a number"),
            "{e}"
        );
        let e = parse("0.5\t1\t1\t3\n")
            .expect_err("fractional frame")
            .to_string();
        assert!(e.contains("not an integer id"), "{e}");
    }

    #[test]
    fn missing_file_is_an_io_error_with_path() {
        let err = read_eth_ucy(Path::new("/nonexistent/x.txt"))
            .expect_err("missing")
            .to_string();
        assert!(err.contains("/nonexistent/x.txt"), "{err}");
    }

    #[test]
    fn reads_every_split_of_the_real_data() -> Result<()> {
        let root = test_data_root();
        // Row totals per split from data/README.md (the upstream provenance notes).
        let expected = [
            (EthUcyScene::Eth, [56842, 12094, 5492]),
            (EthUcyScene::Hotel, [55562, 12323, 6543]),
            (EthUcyScene::Univ, [26514, 8148, 39766]),
            (EthUcyScene::Zara1, [56201, 13074, 5153]),
            (EthUcyScene::Zara2, [52887, 11819, 9722]),
        ];
        for (scene, rows) in expected {
            for (split, n) in [Split::Train, Split::Val, Split::Test]
                .into_iter()
                .zip(rows)
            {
                let mut total = 0;
                for f in scene.split_files(&root, split)? {
                    total += read_eth_ucy(&f)?.len();
                }
                assert_eq!(total, n, "{scene} {}", split.name());
            }
        }
        let univ = EthUcyScene::Univ.split_files(&root, Split::Test)?;
        let names: Vec<_> = univ
            .iter()
            .filter_map(|p| p.file_name()?.to_str())
            .collect();
        assert_eq!(names, ["students001.txt", "students003.txt"]);
        Ok(())
    }

    #[test]
    fn scene_names_parse() {
        assert_eq!(
            "ZARA1".parse::<EthUcyScene>().ok(),
            Some(EthUcyScene::Zara1)
        );
        assert!("zara3".parse::<EthUcyScene>().is_err());
    }
}
