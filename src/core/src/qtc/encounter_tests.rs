//! Canonical encounters checked against states worked out by hand (arithmetic in the comments).
//!
//! Conventions (spec §2.2): d = l_prev − k_prev, mk = k_now − k_prev, ml = l_now − l_prev;
//! q1 = sym(mk·d/|d|), q2 = sym(ml·(−d)/|d|), q3 = sym(d×mk/|d|), q4 = sym((−d)×ml/|d|);
//! sym(v) = '-' if v > q, '+' if v < −q, else '0'; a × b = a.x·b.y − a.y·b.x. Dividing by |d| > 0
//! never changes a sign, so at q = 0 only the numerators are shown.

use super::calculus::Calculus;
use super::config::QtcConfig;
use super::error::Result;
use super::pipeline::qtc_sequence;
use super::step::Point;

fn seq(k: &[Point], l: &[Point], cfg: &QtcConfig) -> Result<Vec<String>> {
    Ok(qtc_sequence(k, l, cfg)?
        .states
        .iter()
        .map(|s| s.to_string())
        .collect())
}

/// Checks the sequence and that the swapped pair gives the swapped states.
fn check(k: &[Point], l: &[Point], cfg: &QtcConfig, want: &[&str]) -> Result<()> {
    assert_eq!(seq(k, l, cfg)?, want);
    let swapped: Vec<String> = qtc_sequence(l, k, cfg)?
        .states
        .iter()
        .map(|s| s.swapped().to_string())
        .collect();
    assert_eq!(swapped, want, "swapped pair");
    Ok(())
}

#[test]
fn head_on_on_one_line_is_all_approach() -> Result<()> {
    // k (0,0)→(1,0)→(2,0), l (5,0)→(4,0)→(3,0).
    // step 0: d = (5,0), mk = (1,0), ml = (−1,0).
    //   q1: mk·d = 5 > 0 → '-';  q2: ml·(−d) = (−1)(−5) = 5 → '-';
    //   q3: d×mk = 5·0 − 0·1 = 0 → '0';  q4: (−d)×ml = (−5)·0 − 0·(−1) = 0 → '0'.
    // step 1: d = (3,0): same signs → '--00'.
    let k = [[0., 0.], [1., 0.], [2., 0.]];
    let l = [[5., 0.], [4., 0.], [3., 0.]];
    check(&k, &l, &QtcConfig::default(), &["--00", "--00"])?;
    // QTC_B gives q1 q2; QTC_BC: now distances 3 m and 1 m → '--' then '--00'.
    check(&k, &l, &QtcConfig::for_calculus(Calculus::B), &["--", "--"])?;
    check(
        &k,
        &l,
        &QtcConfig::for_calculus(Calculus::Bc),
        &["--", "--00"],
    )
}

#[test]
fn head_on_with_offset_passes_right_side() -> Result<()> {
    // k (0,0)→(1,0)→(2,0)→(3,0), l (4,.5)→(3,.5)→(2,.5)→(1,.5); mk = (1,0), ml = (−1,0).
    // step 0: d = (4,.5):  q1: mk·d = 4 → '-';  q2: ml·(−d) = (−1)(−4) = 4 → '-';
    //   q3: d×mk = 4·0 − .5·1 = −.5 → '+';  q4: (−d)×ml = (−4)·0 − (−.5)(−1) = −.5 → '+'.
    // step 1: d = (2,.5): same numerators 2, 2, −.5, −.5 → '--++'.
    // step 2: d = (0,.5): q1: 0 → '0'; q2: (−1)·0 + 0·(−.5) = 0 → '0'; q3, q4 −.5 → '++'.
    let k = [[0., 0.], [1., 0.], [2., 0.], [3., 0.]];
    let l = [[4., 0.5], [3., 0.5], [2., 0.5], [1., 0.5]];
    check(&k, &l, &QtcConfig::default(), &["--++", "--++", "00++"])?;
    // One more step: k (3,0)→(4,0), l (1,.5)→(0,.5); d = (−2,.5):
    //   q1: mk·d = −2 → '+';  q2: ml·(−d) = (−1)(2) = −2 → '+';  q3: (−2)·0 − .5·1 = −.5 → '+';
    //   q4: 2·0 − (−.5)(−1) = −.5 → '+'.
    let k5 = [[0., 0.], [1., 0.], [2., 0.], [3., 0.], [4., 0.]];
    let l5 = [[4., 0.5], [3., 0.5], [2., 0.5], [1., 0.5], [0., 0.5]];
    check(
        &k5,
        &l5,
        &QtcConfig::default(),
        &["--++", "--++", "00++", "++++"],
    )?;
    // collapse merges the first two; validate inserts nothing (every step is a transition).
    let cfg = QtcConfig {
        collapse: true,
        validate: true,
        ..QtcConfig::default()
    };
    check(&k5, &l5, &cfg, &["--++", "00++", "++++"])
}

#[test]
fn overtaking_on_the_left() -> Result<()> {
    // k fast (2 m/step) behind l (1 m/step), l 0.5 m to k's left. mk = (2,0), ml = (1,0).
    // step 0: d = (3,.5):  q1: mk·d = 6 → '-';  q2: ml·(−d) = −3 → '+' (l moves away);
    //   q3: d×mk = 3·0 − .5·2 = −1 → '+';  q4: (−d)×ml = (−3)·0 − (−.5)(1) = .5 → '-'.
    // steps 1, 2: d = (2,.5), (1,.5): numerators (4, −2, −1, .5), (2, −1, −1, .5) → '-++-'.
    // step 3: d = (0,.5): q1: 0 → '0'; q2: 0 → '0'; q3: −.5·2 = −1 → '+'; q4: .5·1 = .5 → '-'.
    // step 4: d = (−1,.5): q1: −2 → '+'; q2: (1)(1) = 1 → '-' (l now moves towards k, ahead);
    //   q3: (−1)·0 − .5·2 = −1 → '+';  q4: 1·0 − (−.5)(1) = .5 → '-'.
    let k = [[0., 0.], [2., 0.], [4., 0.], [6., 0.], [8., 0.], [10., 0.]];
    let l = [
        [3., 0.5],
        [4., 0.5],
        [5., 0.5],
        [6., 0.5],
        [7., 0.5],
        [8., 0.5],
    ];
    check(
        &k,
        &l,
        &QtcConfig::default(),
        &["-++-", "-++-", "-++-", "00+-", "+-+-"],
    )?;
    // QTC_C2 adds q5 '+' (|mk| = 2 > |ml| = 1) and q6: θ_k = angle(mk, d), θ_l = angle(ml, −d).
    //   step 0: θ_k = atan(.5/3) ≈ 0.165, θ_l = π − 0.165 ≈ 2.976 → θ_k < θ_l → '-'.
    //   step 3: θ_k = θ_l = π/2 → '0'.  step 4: θ_k = π − atan(.5) ≈ 2.678, θ_l = atan(.5) → '+'.
    let c2 = QtcConfig::for_calculus(Calculus::C2);
    let got = seq(&k, &l, &c2)?;
    assert_eq!(got, ["-++-+-", "-++-+-", "-++-+-", "00+-+0", "+-+-++"]);
    Ok(())
}

#[test]
fn parallel_side_by_side_only_lateral() -> Result<()> {
    // k (0,0)→(1,0)→(2,0), l (0,1)→(1,1)→(2,1): d = (0,1), mk = ml = (1,0).
    //   q1: mk·d = 0 → '0';  q2: ml·(−d) = 1·0 + 0·(−1) = 0 → '0';
    //   q3: d×mk = 0·0 − 1·1 = −1 → '+' (k moves right of the line k→l);
    //   q4: (−d)×ml = 0·0 − (−1)(1) = 1 → '-' (l moves left of the line l→k).
    let k = [[0., 0.], [1., 0.], [2., 0.]];
    let l = [[0., 1.], [1., 1.], [2., 1.]];
    check(&k, &l, &QtcConfig::default(), &["00+-", "00+-"])?;
    // C2: equal speeds → q5 '0'; θ_k = angle((1,0),(0,1)) = π/2 = θ_l = angle((1,0),(0,−1)) → '0'.
    check(
        &k,
        &l,
        &QtcConfig::for_calculus(Calculus::C2),
        &["00+-00", "00+-00"],
    )?;
    // A 1 m lateral move per step is far above q = 0.1: same states.
    let cfg = QtcConfig {
        threshold: 0.1,
        ..QtcConfig::default()
    };
    check(&k, &l, &cfg, &["00+-", "00+-"])
}

#[test]
fn one_stationary_agent_has_zero_own_symbols() -> Result<()> {
    // k static at (0,0): mk = 0 → q1 = q3 = '0' at any q ≥ 0. l (−2,1)→(−1,1)→(0,1)→(1,1),
    // ml = (1,0).
    // step 0: d = (−2,1): q2: ml·(−d) = (1)(2) + 0·(−1) = 2 → '-'; q4: (−d)×ml = 2·0 − (−1)(1) = 1
    //   → '-'.   step 1: d = (−1,1): q2 = 1 → '-'; q4 = 1·0 − (−1)(1) = 1 → '-'.
    // step 2: d = (0,1): q2 = 0 → '0'; q4 = 0·0 − (−1)(1) = 1 → '-'.
    let k = [[0., 0.]; 4];
    let l = [[-2., 1.], [-1., 1.], [0., 1.], [1., 1.]];
    check(&k, &l, &QtcConfig::default(), &["0-0-", "0-0-", "000-"])?;
    // C2: q5 '-' (0 < 1); q6 '0' because k's angle is undefined (|mk| = 0 ≤ q).
    check(
        &k,
        &l,
        &QtcConfig::for_calculus(Calculus::C2),
        &["0-0--0", "0-0--0", "000--0"],
    )
}

#[test]
fn crossing_paths() -> Result<()> {
    // k walks +x: (0,0)→(1,0)→(2,0)→(3,0); l walks +y across k's path: (3,−2)→(3,−1)→(3,0)→(3,1).
    // mk = (1,0), ml = (0,1).
    // step 0: d = (3,−2): q1: mk·d = 3 → '-';  q2: ml·(−d) = 0·(−3) + 1·2 = 2 → '-';
    //   q3: d×mk = 3·0 − (−2)(1) = 2 → '-' (left);  q4: (−d)×ml = (−3)(1) − 2·0 = −3 → '+'.
    // step 1: d = (2,−1): q1 = 2, q2 = 1, q3 = 2·0 − (−1)(1) = 1, q4 = (−2)(1) − 1·0 = −2 → '---+'.
    // step 2: d = (1,0): q1 = 1 → '-'; q2 = 0·(−1) + 1·0 = 0 → '0'; q3 = 1·0 − 0·1 = 0 → '0';
    //   q4 = (−1)(1) − 0·0 = −1 → '+'.
    let k = [[0., 0.], [1., 0.], [2., 0.], [3., 0.]];
    let l = [[3., -2.], [3., -1.], [3., 0.], [3., 1.]];
    check(&k, &l, &QtcConfig::default(), &["---+", "---+", "-00+"])?;
    // Distance rule, step 0: q1 = sym(|k0−l0| − |k1−l0|) = sym(√13 − √8) = sym(0.78) → '-';
    //   q2 = sym(|k0−l0| − |l1−k0|) = sym(√13 − √10) = sym(0.44) → '-'.
    let dist = QtcConfig {
        q12_rule: super::config::Q12Rule::Distance,
        ..QtcConfig::default()
    };
    assert_eq!(seq(&k, &l, &dist)?[0], "---+");
    Ok(())
}
