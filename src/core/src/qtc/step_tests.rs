//! Tests of the closed form: every row of the spec §2.7 table, degenerate steps, QTC_B, the
//! QTC_BC switch, QTC_C2 q5/q6, strict thresholds and the exact k ↔ l antisymmetry.

use super::*;
use crate::qtc::config::DEFAULT_BC_DISTANCE;

fn cfg(calculus: Calculus, q: f64, q12: Q12Rule) -> QtcConfig {
    QtcConfig {
        calculus,
        threshold: q,
        q12_rule: q12,
        ..QtcConfig::default()
    }
}

fn state(k: [Point; 2], l: [Point; 2], c: &QtcConfig) -> Result<String> {
    Ok(step_state(k, l, c)?.state.to_string())
}

/// Spec §2.7, every row, columns "default q = 0", "default q = 0.01", "distance rule q = 0".
#[test]
fn worked_examples_match_spec_table() -> Result<()> {
    type Row = (
        [Point; 2],
        [Point; 2],
        &'static str,
        &'static str,
        &'static str,
    );
    let rows: [Row; 8] = [
        (
            [[0., 0.], [1., 0.]],
            [[5., 0.], [5., 0.]],
            "-000",
            "-000",
            "-000",
        ),
        (
            [[0., 0.], [0., 1.]],
            [[1., 0.], [1., 0.]],
            "00-0",
            "00-0",
            "+0-0",
        ),
        (
            [[0., 0.], [1., 0.]],
            [[4., 0.], [3., 0.]],
            "--00",
            "--00",
            "--00",
        ),
        (
            [[0., 0.], [1., 1.]],
            [[4., 0.], [3., -1.]],
            "----",
            "----",
            "----",
        ),
        (
            [[0., 0.], [1., -1.]],
            [[4., 0.], [3., 1.]],
            "--++",
            "--++",
            "--++",
        ),
        (
            [[0., 0.], [1., 0.005]],
            [[4., 0.], [4., 0.2]],
            "-0-+",
            "-00+",
            "-+-+",
        ),
        (
            [[0., 0.], [0., 0.]],
            [[3., 0.], [3., 0.]],
            "0000",
            "0000",
            "0000",
        ),
        (
            [[2., 2.], [2., 2.]],
            [[2., 2.], [3., 2.]],
            "0000",
            "0000",
            "0000",
        ),
    ];
    for (i, (k, l, q0, q001, dist)) in rows.into_iter().enumerate() {
        let c0 = cfg(Calculus::C, 0.0, Q12Rule::Projection);
        let c1 = cfg(Calculus::C, 0.01, Q12Rule::Projection);
        let cd = cfg(Calculus::C, 0.0, Q12Rule::Distance);
        assert_eq!(state(k, l, &c0)?, q0, "row {}", i + 1);
        assert_eq!(state(k, l, &c1)?, q001, "row {}", i + 1);
        assert_eq!(state(k, l, &cd)?, dist, "row {}", i + 1);
        // Only the last row is degenerate, in every mode.
        for c in [&c0, &c1, &cd] {
            assert_eq!(step_state(k, l, c)?.degenerate, i == 7, "row {}", i + 1);
        }
    }
    Ok(())
}

#[test]
fn degenerate_gives_all_zero_for_every_calculus() -> Result<()> {
    // Coincident previous positions (1,1); afterwards k moves to (0,1), l to (2,1).
    let k = [[1., 1.], [0., 1.]];
    let l = [[1., 1.], [2., 1.]];
    for (calculus, want) in [
        (Calculus::B, "00"),
        (Calculus::C, "0000"),
        (Calculus::C2, "000000"),
        // QTC_BC: the now distance is 2 m > 1.22 m, so the 2-symbol zero state.
        (Calculus::Bc, "00"),
    ] {
        let s = step_state(k, l, &cfg(calculus, 0.0, Q12Rule::Projection))?;
        assert!(s.degenerate, "{calculus}");
        assert_eq!(s.state.to_string(), want, "{calculus}");
    }
    // QTC_BC with close now positions (1 m apart): the 4-symbol zero state.
    let c = cfg(Calculus::Bc, 0.0, Q12Rule::Projection);
    let s = step_state([[0., 0.], [0., 0.]], [[0., 0.], [1., 0.]], &c)?;
    assert_eq!((s.state.to_string().as_str(), s.degenerate), ("0000", true));
    // The self pair is always degenerate.
    let s = step_state(k, k, &QtcConfig::default())?;
    assert!(s.degenerate && s.state.is_all_zero());
    // Both static but apart: an ordinary, non-degenerate 0000.
    let s = step_state(
        [[0., 0.], [0., 0.]],
        [[3., 0.], [3., 0.]],
        &QtcConfig::default(),
    )?;
    assert!(!s.degenerate && s.state.is_all_zero());
    Ok(())
}

#[test]
fn qtc_b_is_first_two_symbols() -> Result<()> {
    let k = [[0., 0.], [1., 1.]];
    let l = [[4., 0.], [3., -1.]];
    assert_eq!(
        state(k, l, &cfg(Calculus::B, 0.0, Q12Rule::Projection))?,
        "--"
    );
    let k = [[0., 0.], [0., 1.]];
    let l = [[1., 0.], [1., 0.]];
    assert_eq!(
        state(k, l, &cfg(Calculus::B, 0.0, Q12Rule::Distance))?,
        "+0"
    );
    Ok(())
}

#[test]
fn bc_switches_at_exactly_the_distance() -> Result<()> {
    let c = cfg(Calculus::Bc, 0.0, Q12Rule::Projection);
    // k (-0.5,0) -> (0,0) towards l, on the line: q1 '-', q3 '0'; l static at (1.22, 0):
    // q2 '0', q4 '0'. Now distance |(1.22,0) - (0,0)| = sqrt(1.22²) = 1.22 exactly (a
    // correctly rounded sqrt of a correctly rounded square returns the value), so ≤ holds.
    let k = [[-0.5, 0.], [0., 0.]];
    let l = [[DEFAULT_BC_DISTANCE, 0.], [DEFAULT_BC_DISTANCE, 0.]];
    assert_eq!(state(k, l, &c)?, "-000");
    // The next representable distance is beyond: QTC_B.
    let x = f64::from_bits(DEFAULT_BC_DISTANCE.to_bits() + 1);
    assert_eq!(state(k, [[x, 0.], [x, 0.]], &c)?, "-0");
    // Same at a custom, exactly representable distance 1.5: k now (0.5,0), l now (2,0).
    let c15 = QtcConfig {
        bc_distance: 1.5,
        ..c
    };
    assert_eq!(
        state([[0., 0.], [0.5, 0.]], [[2., 0.], [2., 0.]], &c15)?,
        "-000"
    );
    assert_eq!(
        state([[0., 0.], [0.5, 0.]], [[2.01, 0.], [2.01, 0.]], &c15)?,
        "-0"
    );
    // The distance uses the now samples: prev 6 m apart, now 1 m → QTC_C.
    assert_eq!(
        state([[0., 0.], [5., 0.]], [[6., 0.], [6., 0.]], &c)?,
        "-000"
    );
    // prev 1 m apart, now 6 m → QTC_B (k moves away: '+').
    assert_eq!(
        state([[0., 0.], [-5., 0.]], [[1., 0.], [1., 0.]], &c)?,
        "+0"
    );
    Ok(())
}

#[test]
fn c2_speed_and_angle_symbols() -> Result<()> {
    let c = cfg(Calculus::C2, 0.0, Q12Rule::Projection);
    // k (0,0)->(1,1), l (4,0)->(3,-1): the ---- example; |v_k| = |v_l| = √2 → q5 '0';
    // θ_k = angle((1,1),(4,0)) = 45°, θ_l = angle((-1,-1),(-4,0)) = 45° → q6 '0'.
    assert_eq!(
        state([[0., 0.], [1., 1.]], [[4., 0.], [3., -1.]], &c)?,
        "----00"
    );
    // k (0,0)->(2,0): |v_k| = 2, θ_k = 0; l (4,0)->(3,-1): |v_l| = √2, θ_l = 45°.
    // q1 '-', q2 '-', q3 '0' (k on the line), q4 '-', q5 '+' (2 > √2), q6 '-' (0 < 45°).
    assert_eq!(
        state([[0., 0.], [2., 0.]], [[4., 0.], [3., -1.]], &c)?,
        "--0-+-"
    );
    // Undefined angle: l static, so θ_l is undefined and q6 = '0' by convention.
    // k (0,0)->(0,1): q1 '0', q3 '-', θ_k = 90°; l static: q2 q4 '0', q5 '+' (1 > 0).
    assert_eq!(
        state([[0., 0.], [0., 1.]], [[1., 0.], [1., 0.]], &c)?,
        "00-0+0"
    );
    // With q = 0.1, a 0.05 m move is "stationary" for q6 (and q5 compares 0.05 vs 1).
    let cq = cfg(Calculus::C2, 0.1, Q12Rule::Projection);
    // k (0,0)->(0,0.05): q1 0, q3 0 (0.05 ≤ 0.1); l (4,0)->(3,0): q2 '-' (1 > 0.1), q4 0;
    // q5: 0.05 < 1 - 0.1 → '-'; q6 '0' because |v_k| = 0.05 ≤ q.
    assert_eq!(
        state([[0., 0.], [0., 0.05]], [[4., 0.], [3., 0.]], &cq)?,
        "0-00-0"
    );
    // Angular threshold: θ_k = 45°, θ_l = 0° differ by π/4.
    let k = [[0., 0.], [1., 1.]];
    let l = [[4., 0.], [3., 0.]];
    let loose = QtcConfig {
        angle_threshold: 1.0,
        ..c
    };
    let tight = QtcConfig {
        angle_threshold: 0.5,
        ..c
    };
    // q5: √2 > 1 → '+'; q1 '-', q2 '-', q3 '-' (left), q4 '0'.
    assert_eq!(state(k, l, &loose)?, "---0+0");
    assert_eq!(state(k, l, &tight)?, "---0++");
    Ok(())
}

#[test]
fn swapping_k_and_l_swaps_the_state() -> Result<()> {
    let pairs = [
        ([[0., 0.], [1., 0.005]], [[4., 0.], [4., 0.2]]),
        ([[0., 0.], [2., 0.]], [[4., 0.], [3., -1.]]),
        ([[0.3, -1.], [0.1, -0.2]], [[1.5, 0.7], [1.1, 0.9]]),
    ];
    for calculus in Calculus::ALL {
        for q12 in [Q12Rule::Projection, Q12Rule::Distance] {
            let c = cfg(calculus, 0.0, q12);
            for (k, l) in pairs {
                let a = step_state(k, l, &c)?.state;
                let b = step_state(l, k, &c)?.state;
                assert_eq!(a.swapped(), b, "{calculus} {q12:?} {a} {b}");
            }
        }
    }
    Ok(())
}

#[test]
fn comparisons_are_strict_at_threshold() -> Result<()> {
    // d = (4,0), |d| = 4, q = 0.25 (all exact in binary). k moves (0.25, 0.25): projection
    // 4·0.25/4 = 0.25 = q and lateral 4·0.25/4 = 0.25 = q → both '0' (not > q).
    let c = cfg(Calculus::C, 0.25, Q12Rule::Projection);
    let l = [[4., 0.], [4., 0.]];
    assert_eq!(state([[0., 0.], [0.25, 0.25]], l, &c)?, "0000");
    // The next representable value above 0.25 is beyond q: '-' (towards, left).
    let up = f64::from_bits(0.25f64.to_bits() + 1);
    assert_eq!(state([[0., 0.], [up, up]], l, &c)?, "-0-0");
    assert_eq!(state([[0., 0.], [-up, -up]], l, &c)?, "+0+0");
    // q5: |v_k| − |v_l| = 0.25 = q → '0'; k (0,0)→(0,0.75), l (4,0)→(4,0.5).
    let c2 = cfg(Calculus::C2, 0.25, Q12Rule::Projection);
    let got = state([[0., 0.], [0., 0.75]], [[4., 0.], [4., 0.5]], &c2)?;
    // q3: 4·0.75/4 = 0.75 > q → '-'; q4: (−4)·0.5/4 = −0.5 → '+'; q6 '0' (both angles π/2).
    assert_eq!(got, "00-+00");
    Ok(())
}

#[test]
fn swap_is_exact_on_random_pairs() -> Result<()> {
    // The dense labeller derives (j, i) from (i, j); this must be bit-exact.
    let mut s = 0x1234_5678_u64;
    let mut next = move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
    };
    for calculus in Calculus::ALL {
        for q12 in [Q12Rule::Projection, Q12Rule::Distance] {
            for q in [0.0, 0.01, 0.1] {
                let c = QtcConfig {
                    angle_threshold: 0.1,
                    bc_distance: 1.0,
                    ..cfg(calculus, q, q12)
                };
                let quantiser = Quantiser::new(&c)?;
                for _ in 0..5_000 {
                    let kp = [3. * next(), 3. * next()];
                    let lp = [3. * next(), 3. * next()];
                    // Small steps, so that many symbols sit near the threshold.
                    let kn = [kp[0] + 0.2 * next(), kp[1] + 0.2 * next()];
                    let ln = [lp[0] + 0.2 * next(), lp[1] + 0.2 * next()];
                    let a = quantiser.step(kp, kn, lp, ln);
                    let b = quantiser.step(lp, ln, kp, kn);
                    assert_eq!(a.state.swapped(), b.state, "{calculus} {q12:?} q={q}");
                    assert_eq!(a.degenerate, b.degenerate);
                }
            }
        }
    }
    Ok(())
}

#[test]
fn step_state_rejects_bad_input() {
    let c = QtcConfig::default();
    let bad = step_state([[f64::NAN, 0.], [0., 0.]], [[1., 0.], [1., 0.]], &c);
    assert!(matches!(bad, Err(QtcError::NonFinite { index: 0, .. })));
    let c = QtcConfig {
        threshold: -1.0,
        ..c
    };
    assert!(step_state([[0., 0.], [0., 0.]], [[1., 0.], [1., 0.]], &c).is_err());
}
