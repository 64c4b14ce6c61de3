//! Training-time augmentation of scene windows: a random rotation of the whole scene (full
//! circle) and, with probability 1/2, a mirror image (y → −y before the rotation); optionally
//! a random scale (`--augment-speed F`: a factor log-uniform in [1/F, F], or in [1, F] with
//! `--augment-speed-up-only`).
//!
//! Rotation and mirror keep every distance, speed and (mirror aside) every turn of the scene, so
//! the QTC states behind the NeuroSyM weights are unchanged: QTC_C compares distances and sides,
//! and a mirror swaps left and right, which maps each state to one with as many conceptual
//! neighbours (the CND is symmetric in the sign of the side symbols). The weights of the original
//! window are kept. A scale keeps every side and the sign of every distance change, so QTC
//! states change only where a distance change crosses the threshold (0.01 m per step); the
//! original weights are kept then too, an approximation for those few pairs.

use neurosym_core::rng::Rng;
use neurosym_core::window::SceneWindow;

/// How a window is transformed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transform {
    /// Rotation angle, radians.
    pub angle: f64,
    /// Mirror (y → −y) before rotating.
    pub mirror: bool,
    /// Factor of every coordinate (after rotating), 1 without speed augmentation.
    pub scale: f64,
}

impl Transform {
    /// Draws a transform: angle ~ U(0, 2π), then mirror with probability 1/2, then, when
    /// `max_scale` > 1, a scale log-uniform in [1/max_scale, max_scale] (with `max_scale` = 1 no
    /// third draw: the same transforms as before the option existed).
    pub fn draw(rng: &mut Rng, max_scale: f64) -> Self {
        let l = max_scale.ln();
        Self::draw_log_scale(rng, -l, l)
    }

    /// Draws a transform as [`Transform::draw`] does, with the scale's logarithm uniform in
    /// [`ln_low`, `ln_high`] when `ln_high` > `ln_low` (else no third draw and a scale of 1):
    /// `-ln F, ln F` is `--augment-speed F`, `0, ln F` its `--augment-speed-up-only`.
    pub fn draw_log_scale(rng: &mut Rng, ln_low: f64, ln_high: f64) -> Self {
        let angle = rng.uniform(0.0, std::f64::consts::TAU);
        let mirror = rng.uniform(0.0, 1.0) < 0.5;
        let scale = if ln_high > ln_low {
            rng.uniform(ln_low, ln_high).exp()
        } else {
            1.0
        };
        Self {
            angle,
            mirror,
            scale,
        }
    }

    /// Applies the transform to a point (about the origin).
    pub fn apply(&self, p: [f64; 2]) -> [f64; 2] {
        let (x, y) = (p[0], if self.mirror { -p[1] } else { p[1] });
        let (s, c) = self.angle.sin_cos();
        [self.scale * (c * x - s * y), self.scale * (s * x + c * y)]
    }

    /// A copy of `w` with every position transformed.
    pub fn window(&self, w: &SceneWindow) -> SceneWindow {
        SceneWindow {
            positions: w.positions.iter().map(|&p| self.apply(p)).collect(),
            ..w.clone()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn window() -> SceneWindow {
        SceneWindow {
            source: 0,
            start_frame: 0,
            agent_ids: vec![1, 2],
            positions: vec![
                [0.0, 0.0],
                [5.0, 1.0],
                [0.4, 0.1],
                [4.6, 1.2],
                [0.8, 0.3],
                [4.1, 1.2],
            ],
            non_linear: vec![false, false],
        }
    }

    /// Displacements turn by the angle (and flip with the mirror); distances and speeds stay.
    #[test]
    fn transformed_windows_are_rotated_copies() {
        let w = window();
        let mut rng = Rng::new(3);
        for _ in 0..20 {
            let tr = Transform::draw(&mut rng, 1.0);
            let v = tr.window(&w);
            for t in 0..3 {
                for a in 0..2 {
                    let (r0, r1) = (w.rel(t, a), v.rel(t, a));
                    let m = [r0[0], if tr.mirror { -r0[1] } else { r0[1] }];
                    let (s, c) = tr.angle.sin_cos();
                    assert!((r1[0] - (c * m[0] - s * m[1])).abs() < 1e-12);
                    assert!((r1[1] - (s * m[0] + c * m[1])).abs() < 1e-12);
                }
                let d = |w: &SceneWindow| {
                    let (p, q) = (w.pos(t, 0), w.pos(t, 1));
                    (p[0] - q[0]).hypot(p[1] - q[1])
                };
                assert!((d(&w) - d(&v)).abs() < 1e-12);
            }
        }
    }

    /// A scale multiplies every speed and distance by its factor; the factors stay within
    /// [1/F, F] and fall on both sides of 1; F = 1 draws exactly the old transforms.
    #[test]
    fn scaled_windows_scale_speeds_and_distances() {
        let w = window();
        let mut rng = Rng::new(5);
        let mut below = 0;
        for _ in 0..200 {
            let tr = Transform::draw(&mut rng, 2.0);
            assert!((0.5..=2.0).contains(&tr.scale), "scale {}", tr.scale);
            below += usize::from(tr.scale < 1.0);
            let v = tr.window(&w);
            let norm = |r: [f64; 2]| r[0].hypot(r[1]);
            for t in 1..3 {
                let (s0, s1) = (norm(w.rel(t, 0)), norm(v.rel(t, 0)));
                assert!((s1 - tr.scale * s0).abs() < 1e-12);
            }
            let d = |w: &SceneWindow| {
                let (p, q) = (w.pos(2, 0), w.pos(2, 1));
                (p[0] - q[0]).hypot(p[1] - q[1])
            };
            assert!((d(&v) - tr.scale * d(&w)).abs() < 1e-12);
        }
        assert!((60..140).contains(&below), "{below} of 200 below 1");
        // F = 1 takes two numbers from the generator, as the draw did before the option
        let (mut a, mut b) = (Rng::new(7), Rng::new(7));
        assert_eq!(Transform::draw(&mut a, 1.0).scale, 1.0);
        b.uniform(0.0, 1.0);
        b.uniform(0.0, 1.0);
        assert_eq!(a.uniform(0.0, 1.0), b.uniform(0.0, 1.0));
    }

    /// Over many draws both mirror states and the whole circle occur.
    #[test]
    fn draws_cover_the_circle_and_both_mirrors() {
        let mut rng = Rng::new(9);
        let draws: Vec<Transform> = (0..400).map(|_| Transform::draw(&mut rng, 1.0)).collect();
        let mirrored = draws.iter().filter(|t| t.mirror).count();
        assert!((150..250).contains(&mirrored), "{mirrored} of 400 mirrored");
        for q in 0..4 {
            let lo = q as f64 * std::f64::consts::FRAC_PI_2;
            let hi = lo + std::f64::consts::FRAC_PI_2;
            assert!(
                draws.iter().any(|t| (lo..hi).contains(&t.angle)),
                "no angle in quadrant {q}"
            );
        }
    }

    /// Up only: every factor in [1, F], spread over it; the angle and mirror are drawn as for
    /// the symmetric range, so the two differ only in the scale.
    #[test]
    fn up_only_scales_never_slow_a_scene() {
        let (mut a, mut b) = (Rng::new(9), Rng::new(9));
        let mut above_sqrt2 = 0;
        for _ in 0..200 {
            let up = Transform::draw_log_scale(&mut a, 0.0, 2f64.ln());
            let both = Transform::draw(&mut b, 2.0);
            assert!((1.0..=2.0).contains(&up.scale), "scale {}", up.scale);
            above_sqrt2 += usize::from(up.scale > 2f64.sqrt());
            assert_eq!((up.angle, up.mirror), (both.angle, both.mirror));
        }
        assert!(
            (60..140).contains(&above_sqrt2),
            "{above_sqrt2} of 200 above √2"
        );
    }
}
