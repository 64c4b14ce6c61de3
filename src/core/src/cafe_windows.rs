//! The JRDB café's Social-GAN windows, split in time: the café as a second domain for choosing
//! and reporting SGAN-family models (issue 26).
//!
//! The windows are cut as for ETH/UCY ([`windows_from_rows`], `obs_len + pred_len` frames of
//! 0.4 s, agents present throughout) and split as the DA-RNN's café windows are
//! ([`crate::cluster::chronological_split`]): sorted by start frame, the first ⌊0.8·n⌋ train, the
//! next ⌊0.9·n⌋ − ⌊0.8·n⌋ val, the rest test. Windows at a cut share frames (a val window's inputs
//! can be a train window's targets), as in the DA-RNN's split.

use std::path::Path;

use crate::Result;
use crate::dataset::{JRDB_CAFE_FILE, Row, Split, read_jrdb};
use crate::window::{SceneWindow, WindowConfig, windows_from_rows};

/// The café's rows as ETH/UCY rows (frame, pedestrian, x, y; robot frame, metres).
pub fn cafe_rows(path: &Path) -> Result<Vec<Row>> {
    Ok(read_jrdb(path)?
        .into_iter()
        .map(|r| Row {
            frame: r.frame,
            ped: r.ped,
            x: r.x,
            y: r.y,
        })
        .collect())
}

/// The windows of one time split of the café under the data `root`; `source` is written into
/// every window (its index among the caller's files).
pub fn cafe_windows(
    root: &Path,
    split: Split,
    config: &WindowConfig,
    source: usize,
) -> Result<Vec<SceneWindow>> {
    config.check()?;
    let rows = cafe_rows(&root.join(JRDB_CAFE_FILE))?;
    Ok(time_split(windows_from_rows(&rows, config, source), split))
}

/// One split of `windows` in time: sorted by start frame, the first 80 % train, the next 10 %
/// val, the rest test (floor at both cuts).
pub fn time_split(mut windows: Vec<SceneWindow>, split: Split) -> Vec<SceneWindow> {
    windows.sort_by_key(|w| w.start_frame);
    let n = windows.len();
    let (a, b) = (n * 8 / 10, n * 9 / 10);
    match split {
        Split::Train => windows.drain(..a).collect(),
        Split::Val => windows.drain(a..b).collect(),
        Split::Test => windows.drain(b..).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dataset::test_data_root;

    #[test]
    fn the_three_splits_partition_the_windows_in_time() -> Result<()> {
        let root = test_data_root();
        let cfg = WindowConfig::sgan(12);
        let [train, val, test] =
            [Split::Train, Split::Val, Split::Test].map(|s| cafe_windows(&root, s, &cfg, 0));
        let (train, val, test) = (train?, val?, test?);
        let all = windows_from_rows(&cafe_rows(&root.join(JRDB_CAFE_FILE))?, &cfg, 0);
        assert_eq!(train.len() + val.len() + test.len(), all.len());
        assert_eq!(train.len(), all.len() * 8 / 10);
        assert_eq!(val.len(), all.len() * 9 / 10 - all.len() * 8 / 10);
        let last = |w: &[SceneWindow]| w.iter().map(|w| w.start_frame).max();
        let first = |w: &[SceneWindow]| w.iter().map(|w| w.start_frame).min();
        assert!(last(&train) < first(&val) && last(&val) < first(&test));
        Ok(())
    }
}
