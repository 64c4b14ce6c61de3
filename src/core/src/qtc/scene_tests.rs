//! Tests of the dense scene labeller: self and first-frame weights, absent agents, symmetry,
//! agreement with the pairwise function, buffer reuse and shape errors.

use super::*;
use crate::qtc::pipeline::raw_states;

/// Deterministic random walk scene: P agents, T frames, time-major; tiny LCG, no rand crate.
fn walk(p: usize, t: usize, seed: u64) -> Vec<Point> {
    let mut s = seed;
    let mut next = move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
    };
    let mut pos: Vec<Point> = (0..p).map(|_| [8.0 * next(), 8.0 * next()]).collect();
    for f in 1..t {
        for a in 0..p {
            let prev = pos[(f - 1) * p + a];
            // Agent 0 stays put, so static pairs appear too.
            let step = if a == 0 {
                [0.0, 0.0]
            } else {
                [0.8 * next(), 0.8 * next()]
            };
            pos.push([prev[0] + step[0], prev[1] + step[1]]);
        }
    }
    pos
}

fn track(pos: &[Point], p: usize, a: usize) -> Vec<Point> {
    pos.iter().skip(a).step_by(p).copied().collect()
}

#[test]
fn self_is_one_and_first_frame_zero() -> Result<()> {
    let (p, t) = (4, 6);
    let labels = label_scene(&walk(p, t, 1), None, p, t, &QtcConfig::default())?;
    assert_eq!(labels.weights().len(), p * p * t);
    assert_eq!(labels.states().len(), p * p * (t - 1));
    for i in 0..p {
        for j in 0..p {
            for f in 0..t {
                let w = labels.weight(i, j, f);
                if i == j {
                    assert_eq!(w, Some(1.0));
                } else if f == 0 {
                    assert_eq!(w, Some(0.0));
                } else {
                    assert!(w.is_some_and(|w| w > 0.0 && w <= 1.0 / 9.0 + 1e-6));
                }
            }
        }
        // The self pair's states are the flagged all-zero state.
        assert_eq!(labels.state(i, i, 0), Some((40, StepFlag::Degenerate)));
    }
    Ok(())
}

#[test]
fn dense_labels_agree_with_pairwise_function() -> Result<()> {
    let (p, t) = (7, 9);
    let pos = walk(p, t, 7);
    for calculus in Calculus::ALL {
        for q in [0.0, 0.05] {
            let cfg = QtcConfig {
                calculus,
                threshold: q,
                bc_distance: 3.0,
                ..Default::default()
            };
            let labeller = SceneLabeller::new(&cfg)?;
            let labels = labeller.label(&pos, None, p, t)?;
            for i in 0..p {
                for j in 0..p {
                    let raw = raw_states(&track(&pos, p, i), &track(&pos, p, j), &cfg)?;
                    for (s, step) in raw.iter().enumerate() {
                        let want = calculus.index(&step.state)?;
                        let flag = if step.degenerate {
                            StepFlag::Degenerate
                        } else {
                            StepFlag::Valid
                        };
                        assert_eq!(labels.state(i, j, s), Some((want, flag)), "{calculus}");
                        if i != j {
                            let alpha = labeller.alpha_table().get(want);
                            assert_eq!(labels.weight(i, j, s + 1), alpha, "{calculus}");
                        }
                    }
                }
            }
        }
    }
    Ok(())
}

#[test]
fn alpha_is_symmetric_in_pair() -> Result<()> {
    let (p, t) = (6, 8);
    let pos = walk(p, t, 3);
    for calculus in Calculus::ALL {
        let labels = label_scene(&pos, None, p, t, &QtcConfig::for_calculus(calculus))?;
        for i in 0..p {
            for j in 0..p {
                for f in 0..t {
                    assert_eq!(labels.weight(i, j, f), labels.weight(j, i, f), "{calculus}");
                }
            }
        }
    }
    Ok(())
}

#[test]
fn absent_agents_get_zero_weight() -> Result<()> {
    let (p, t) = (3, 5);
    let mut pos = walk(p, t, 5);
    let mut present = vec![true; p * t];
    // Agent 2 is absent at frame 2; its coordinates there are garbage and must be ignored.
    present[2 * p + 2] = false;
    pos[2 * p + 2] = [f64::NAN, f64::INFINITY];
    let labels = label_scene(&pos, Some(&present), p, t, &QtcConfig::default())?;
    for other in 0..2 {
        for (a, b) in [(2, other), (other, 2)] {
            // Steps 1→2 and 2→3 have no state: frames 2 and 3 weigh 0.
            assert_eq!(labels.weight(a, b, 2), Some(0.0));
            assert_eq!(labels.weight(a, b, 3), Some(0.0));
            assert_eq!(labels.state(a, b, 1), Some((NO_STATE, StepFlag::Missing)));
            assert_eq!(labels.state(a, b, 2), Some((NO_STATE, StepFlag::Missing)));
            assert!(labels.weight(a, b, 1).is_some_and(|w| w > 0.0));
            assert!(labels.weight(a, b, 4).is_some_and(|w| w > 0.0));
        }
    }
    assert_eq!(labels.weight(0, 1, 2).map(|w| w > 0.0), Some(true));
    assert_eq!(labels.weight(2, 2, 2), Some(1.0));
    Ok(())
}

#[test]
fn weights_into_matches_label_and_buffers_are_reused() -> Result<()> {
    let labeller = SceneLabeller::new(&QtcConfig::default())?;
    let mut out = SceneLabels::new();
    let (p, t) = (9, 8);
    let big = walk(p, t, 11);
    labeller.label_into(&big, None, p, t, &mut out)?;
    let mut w = vec![f32::NAN; p * p * t];
    labeller.weights_into(&big, None, p, t, &mut w)?;
    assert_eq!(w, out.weights());
    // A smaller scene into the same buffers equals a fresh labelling.
    let small = walk(3, 4, 12);
    labeller.label_into(&small, None, 3, 4, &mut out)?;
    assert_eq!(out, labeller.label(&small, None, 3, 4)?);
    Ok(())
}

#[test]
fn shape_and_value_errors() -> Result<()> {
    let labeller = SceneLabeller::new(&QtcConfig::default())?;
    let pos = walk(2, 3, 1);
    assert!(matches!(
        labeller.label(&pos, None, 2, 4),
        Err(QtcError::SceneShape {
            what: "positions",
            expected: 8,
            found: 6
        })
    ));
    assert!(matches!(
        labeller.label(&pos, Some(&[true; 5]), 2, 3),
        Err(QtcError::SceneShape {
            what: "present",
            ..
        })
    ));
    let mut w = vec![0.0; 11];
    assert!(matches!(
        labeller.weights_into(&pos, None, 2, 3, &mut w),
        Err(QtcError::SceneShape {
            what: "weights",
            expected: 12,
            found: 11
        })
    ));
    let mut bad = pos.clone();
    bad[3] = [f64::NAN, 0.0];
    assert!(matches!(
        labeller.label(&bad, None, 2, 3),
        Err(QtcError::NonFinite { index: 1, .. })
    ));
    // Edge sizes: one frame (no steps), no agents.
    let one = labeller.label(&pos[..2], None, 2, 1)?;
    assert_eq!(one.weights(), [1.0, 0.0, 0.0, 1.0]);
    assert!(one.states().is_empty());
    assert!(labeller.label(&[], None, 0, 8)?.weights().is_empty());
    Ok(())
}
