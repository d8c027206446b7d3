//! How well a registration pins its pose down: the covariance of the Gauss-Newton estimate,
//! `Σ = σ̂² H⁻¹`, and its worst translation and rotation standard deviations, each in its
//! own unit (metres, radians) so that a degenerate scene is told by thresholds that mean
//! something.

use crate::math::{Mat3, Mat6};
use nalgebra::SymmetricEigen;
use serde::{Deserialize, Serialize};

/// The covariance of a registered pose, tangent order `[translation; rotation]` (left
/// perturbation, as in registration).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PoseUncertainty {
    /// `σ̂² H⁻¹` (m², m·rad, rad²); directions the residuals do not constrain get a variance
    /// of `f64::INFINITY`-like size (`1e12` times the best-constrained one).
    pub covariance: Mat6,
}

impl PoseUncertainty {
    /// The covariance of a least-squares estimate with normal matrix `h` (`Σ wᵢ JᵢᵀJᵢ`) and
    /// residual variance `sigma_sq` (m²).
    pub fn new(h: &Mat6, sigma_sq: f64) -> PoseUncertainty {
        let eigen = SymmetricEigen::new(*h);
        let largest = eigen.eigenvalues.max().max(1e-300);
        let mut inverse = Mat6::zeros();
        for (k, &value) in eigen.eigenvalues.iter().enumerate() {
            let v = eigen.eigenvectors.column(k);
            // A direction with no information gets a huge, finite variance.
            inverse += v * v.transpose() / value.max(1e-12 * largest);
        }
        PoseUncertainty {
            covariance: inverse * sigma_sq,
        }
    }

    /// The standard deviation (m) of the translation along its worst direction.
    pub fn translation_std(&self) -> f64 {
        worst_std(&self.covariance.fixed_view::<3, 3>(0, 0).into_owned())
    }

    /// The standard deviation (rad) of the rotation about its worst axis.
    pub fn rotation_std(&self) -> f64 {
        worst_std(&self.covariance.fixed_view::<3, 3>(3, 3).into_owned())
    }
}

fn worst_std(block: &Mat3) -> f64 {
    block.symmetric_eigenvalues().max().max(0.0).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vec6;

    #[test]
    fn a_diagonal_system_gives_its_standard_deviations() {
        let h = Mat6::from_diagonal(&Vec6::new(100.0, 400.0, 25.0, 1e4, 4e4, 1e6));
        let u = PoseUncertainty::new(&h, 0.01);
        // σ² / h: the worst translation is z (0.01 / 25), the worst rotation x (0.01 / 1e4).
        assert!((u.translation_std() - 0.02).abs() < 1e-12);
        assert!((u.rotation_std() - 0.001).abs() < 1e-12);
    }

    #[test]
    fn an_unconstrained_direction_has_a_huge_finite_deviation() {
        let mut h = Mat6::identity() * 1e3;
        h[(0, 0)] = 0.0; // nothing constrains x (a corridor along x)
        let u = PoseUncertainty::new(&h, 0.01);
        assert!(u.translation_std().is_finite() && u.translation_std() > 1e3);
        assert!(u.rotation_std() < 0.01);
    }
}
