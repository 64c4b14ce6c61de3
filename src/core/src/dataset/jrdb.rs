//! JRDB `bytes-cafe-2019-02-07_0` at 2.5 Hz (JRDB-Traj CSV, 12 columns; see the dataset's
//! PROVENANCE.md) and the café's static key objects.

use std::path::Path;

use super::{parse_id, parse_number, read_text};
use crate::{Error, Result};

/// The staged CSV, relative to the data root.
pub const JRDB_CAFE_FILE: &str = "jrdb/bytes-cafe-2019-02-07_0.csv";

/// JRDB frames per row step in the staged CSV (every 6th frame of 15 fps).
pub const JRDB_FRAME_STEP: i64 = 6;

/// Seconds per row step (6 frames at 15 fps).
pub const JRDB_TIME_STEP: f64 = 0.4;

/// One row of the JRDB-Traj CSV (pixel box columns are parsed for validation but not kept).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JrdbRow {
    /// JRDB frame index (15 fps; multiples of 6 here).
    pub frame: i64,
    /// Pedestrian number from `pedestrian:N`.
    pub ped: i64,
    /// Box centre x, metres, robot frame (x forward).
    pub x: f64,
    /// Box centre y, metres, robot frame (y left).
    pub y: f64,
    /// Box height, metres.
    pub h: f64,
    /// Box yaw about +z, radians (not normalised in the file).
    pub rot_z: f64,
}

/// A static key object of the scene, treated by the DA-RNN as a constant agent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StaticObject {
    /// Name, as in the original NeuroSyM code (without its `z` sorting prefix).
    pub name: &'static str,
    /// x, metres (robot frame).
    pub x: f64,
    /// y, metres (robot frame).
    pub y: f64,
}

/// The café's four key objects (NeuroSyM `qtc_2d/lib/objects.cpp`), in the project's member order:
/// order point, pick-up point, exit door, water point.
pub const CAFE_OBJECTS: [StaticObject; 4] = [
    StaticObject {
        name: "bar-order-pt",
        x: 1.8,
        y: 1.25,
    },
    StaticObject {
        name: "bar-ready-pt",
        x: 2.0,
        y: -1.25,
    },
    StaticObject {
        name: "exit-door",
        x: -1.8,
        y: -4.6,
    },
    StaticObject {
        name: "water-filling-pt",
        x: 0.8,
        y: -4.3,
    },
];

/// Reads the JRDB-Traj CSV.
pub fn read_jrdb(path: &Path) -> Result<Vec<JrdbRow>> {
    parse_jrdb(&read_text(path)?, path)
}

/// Parses JRDB-Traj CSV text; `path` is only used in error messages.
pub fn parse_jrdb(text: &str, path: &Path) -> Result<Vec<JrdbRow>> {
    const NAMES: [&str; 12] = [
        "frame",
        "ped_id",
        "x",
        "y",
        "h",
        "w",
        "l",
        "rot_z",
        "bb_left",
        "bb_top",
        "bb_width",
        "bb_height",
    ];
    let mut rows = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line_no = i + 1;
        if line.trim().is_empty() {
            continue;
        }
        let fields: Vec<&str> = line.split(',').collect();
        if fields.len() != NAMES.len() {
            return Err(Error::Parse {
                path: path.to_path_buf(),
                line: line_no,
                message: format!(
                    "expected 12 comma-separated columns, found {}",
                    fields.len()
                ),
            });
        }
        let mut values = [0.0; 12];
        for (k, (field, name)) in fields.iter().zip(NAMES).enumerate() {
            values[k] = parse_number(field, path, line_no, name)?;
        }
        rows.push(JrdbRow {
            frame: parse_id(fields[0], path, line_no, "frame")?,
            ped: parse_id(fields[1], path, line_no, "ped_id")?,
            x: values[2],
            y: values[3],
            h: values[4],
            rot_z: values[7],
        });
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dataset::test_data_root;
    use std::collections::BTreeSet;

    #[test]
    fn reads_the_staged_cafe_scene() -> Result<()> {
        let rows = read_jrdb(&test_data_root().join(JRDB_CAFE_FILE))?;
        // Counts from data/README.md (the upstream provenance notes).
        assert_eq!(rows.len(), 6547);
        let frames: BTreeSet<i64> = rows.iter().map(|r| r.frame).collect();
        assert_eq!(frames.len(), 288);
        assert!(frames.iter().all(|f| f % JRDB_FRAME_STEP == 0));
        let peds: BTreeSet<i64> = rows.iter().map(|r| r.ped).collect();
        assert_eq!(peds.len(), 37);
        assert_eq!(
            rows[0],
            JrdbRow {
                frame: 0,
                ped: 14,
                x: -4.20404,
                y: 0.95873,
                h: 2.08097,
                rot_z: -1.63424
            }
        );
        Ok(())
    }

    #[test]
    fn malformed_rows_name_the_line() {
        let p = Path::new("cafe.csv");
        let e = parse_jrdb("0,1,2,3\n", p).expect_err("short").to_string();
        assert!(
            e.contains("cafe.csv:1") && e.contains("12 comma-separated"),
            "{e}"
        );
        let good = "0,14,-4.2,0.9,2.0,0.55,1.04,-1.6,19,160,133,166";
        let e = parse_jrdb(
            &format!("{good}\n0,14,x,0.9,2.0,0.55,1.04,-1.6,19,160,133,166\n"),
            p,
        )
        .expect_err("bad x")
        .to_string();
        assert!(e.contains("cafe.csv:2") && e.contains("column x"), "{e}");
        let e = parse_jrdb("0,14,-4.2,NaN,2.0,0.55,1.04,-1.6,19,160,133,166\n", p)
            .expect_err("nan")
            .to_string();
        assert!(e.contains("not finite"), "{e}");
    }
}
