//! The evaluation's robustness transforms (both seeded): a random yaw, and an occlusion that
//! removes the points of a random horizontal field of view.

use crate::scan::LabelledScan;
use rand::{Rng, SeedableRng};
use std::f32::consts::PI;

/// A perturbation applied to every scan of a robustness experiment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Perturbation {
    /// Rotate the scan about the sensor's z axis by a yaw drawn from `[-max_deg, max_deg]`.
    Rotation {
        /// Largest absolute yaw in degrees (the paper: 30; its sign is ignored, and NaN means
        /// no rotation).
        max_deg: f32,
    },
    /// Remove the points whose azimuth lies in a randomly placed window of `fov_deg`.
    Occlusion {
        /// Width of the removed field of view in degrees (the paper: 30).
        fov_deg: f32,
    },
}

impl Perturbation {
    /// The paper's rotation experiment: yaw in [-30, 30] degrees.
    pub const PAPER_ROTATION: Perturbation = Perturbation::Rotation { max_deg: 30.0 };
    /// The paper's occlusion experiment: a 30 degree field of view removed.
    pub const PAPER_OCCLUSION: Perturbation = Perturbation::Occlusion { fov_deg: 30.0 };

    /// Applies the perturbation drawn from `seed` and returns the angle drawn (the yaw, or the
    /// start azimuth of the removed window), in degrees.
    ///
    /// ```
    /// use semgraph::robustness::Perturbation;
    /// use semgraph::{Label, LabelledScan, Scan};
    /// let mut scan = LabelledScan {
    ///     scan: Scan { xyz: vec![[1.0, 0.0, 0.0]], remission: vec![0.0] },
    ///     labels: vec![Label::new(10, 0)],
    ///     dropped_non_finite: 0,
    /// };
    /// let yaw = Perturbation::PAPER_ROTATION.apply(&mut scan, 3);
    /// assert!(yaw.abs() <= 30.0);
    /// assert!((scan.scan.xyz[0][0] - yaw.to_radians().cos()).abs() < 1e-6);
    /// ```
    pub fn apply(&self, scan: &mut LabelledScan, seed: u64) -> f32 {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        match *self {
            Perturbation::Rotation { max_deg } => {
                // A yaw beyond a half turn is one within it; NaN rotates nothing.
                let max = if max_deg.is_nan() {
                    0.0
                } else {
                    max_deg.abs().min(180.0)
                };
                let yaw = rng.random_range(-max..=max);
                let (s, c) = yaw.to_radians().sin_cos();
                for p in &mut scan.scan.xyz {
                    *p = [c * p[0] - s * p[1], s * p[0] + c * p[1], p[2]];
                }
                yaw
            }
            Perturbation::Occlusion { fov_deg } => {
                let start = rng.random_range(-180.0..180.0f32);
                let fov = fov_deg.to_radians();
                let start_rad = start.to_radians();
                scan.retain(|p| (p[1].atan2(p[0]) - start_rad).rem_euclid(2.0 * PI) >= fov);
                start
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Label, Scan};

    fn ring(n: usize) -> LabelledScan {
        let xyz = (0..n).map(|i| {
            let a = i as f32 / n as f32 * 2.0 * PI;
            [10.0 * a.cos(), 10.0 * a.sin(), 0.5]
        });
        let xyz: Vec<[f32; 3]> = xyz.collect();
        LabelledScan {
            labels: vec![Label::new(50, 0); n],
            scan: Scan {
                remission: vec![0.3; n],
                xyz,
            },
            dropped_non_finite: 0,
        }
    }

    #[test]
    fn occlusion_removes_a_twelfth_of_a_uniform_ring() {
        let mut scan = ring(3600);
        Perturbation::PAPER_OCCLUSION.apply(&mut scan, 11);
        let removed = 3600 - scan.scan.len();
        assert!((295..=305).contains(&removed), "removed {removed}");
        assert_eq!(scan.labels.len(), scan.scan.len());
    }

    #[test]
    fn rotation_is_seeded_and_keeps_ranges() {
        let (mut a, mut b) = (ring(100), ring(100));
        let ya = Perturbation::PAPER_ROTATION.apply(&mut a, 5);
        let yb = Perturbation::PAPER_ROTATION.apply(&mut b, 5);
        assert_eq!((ya, &a), (yb, &b));
        assert!(
            a.scan
                .xyz
                .iter()
                .all(|p| ((p[0].hypot(p[1])) - 10.0).abs() < 1e-4)
        );
        assert_ne!(a, ring(100));
    }

    #[test]
    fn a_negative_or_nan_yaw_bound_rotates_within_its_magnitude_or_not_at_all() {
        for seed in 0..20 {
            let yaw = Perturbation::Rotation { max_deg: -10.0 }.apply(&mut ring(4), seed);
            assert!(yaw.abs() <= 10.0, "{yaw}");
        }
        let mut scan = ring(4);
        let yaw = Perturbation::Rotation { max_deg: f32::NAN }.apply(&mut scan, 1);
        assert_eq!((yaw, scan), (0.0, ring(4)));
    }
}
