//! The generator's learning-rate schedule (`--g-lr-final`): cosine decay from `--g-lr` at the
//! first iteration to `--g-lr-final` at the last. A function of the iteration alone, so a resumed
//! run continues it exactly.

/// The learning rate of 0-based `iteration` of `iterations`: `end + (start − end) · (1 + cos(π·s))
/// / 2` with `s = iteration / (iterations − 1)`; `start` at the first iteration, `end` at the last.
pub fn cosine_lr(start: f64, end: f64, iteration: u64, iterations: u64) -> f64 {
    let s = if iterations > 1 {
        (iteration.min(iterations - 1)) as f64 / (iterations - 1) as f64
    } else {
        0.0
    };
    end + (start - end) * 0.5 * (1.0 + (std::f64::consts::PI * s).cos())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cosine_runs_from_start_to_end_and_falls_monotonically() {
        let (start, end, n) = (1e-3, 1e-5, 101);
        assert_eq!(cosine_lr(start, end, 0, n), start);
        assert!((cosine_lr(start, end, n - 1, n) - end).abs() < 1e-18);
        assert!((cosine_lr(start, end, 50, n) - (start + end) / 2.0).abs() < 1e-15);
        let lrs: Vec<f64> = (0..n).map(|i| cosine_lr(start, end, i, n)).collect();
        assert!(lrs.windows(2).all(|w| w[1] < w[0]), "{lrs:?}");
        // a one-iteration run and iterations past the end stay in range
        assert_eq!(cosine_lr(start, end, 0, 1), start);
        assert!((cosine_lr(start, end, n + 5, n) - end).abs() < 1e-18);
    }
}
