//! Geometric verification: how well a registered source fits its target.

use serde::{Deserialize, Serialize};

/// Residual statistics of a registration at its final pose.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Fitness {
    /// Source points that found a same-label line or plane.
    pub correspondences: usize,
    /// Source points in all.
    pub source_points: usize,
    /// Mean absolute point-to-line / point-to-plane distance (m) of the correspondences.
    pub mean_residual: f64,
    /// Share of all source points with a correspondence closer than the inlier distance.
    pub inlier_ratio: f64,
}

impl Fitness {
    /// Statistics of absolute `residuals` out of `source_points`, inliers below
    /// `inlier_distance`.
    pub fn new(residuals: &[f64], source_points: usize, inlier_distance: f64) -> Fitness {
        let inliers = residuals.iter().filter(|r| **r < inlier_distance).count();
        Fitness {
            correspondences: residuals.len(),
            source_points,
            mean_residual: if residuals.is_empty() {
                f64::INFINITY
            } else {
                residuals.iter().sum::<f64>() / residuals.len() as f64
            },
            inlier_ratio: inliers as f64 / source_points.max(1) as f64,
        }
    }
}

/// Thresholds that accept a registration as a loop constraint.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FitnessThresholds {
    /// The mean residual must be at most this (m).
    pub max_mean_residual: f64,
    /// The inlier ratio must be at least this.
    pub min_inlier_ratio: f64,
}

impl Default for FitnessThresholds {
    /// A mean residual of at most 0.1 m and at least half of the points inliers.
    fn default() -> Self {
        FitnessThresholds {
            max_mean_residual: 0.1,
            min_inlier_ratio: 0.5,
        }
    }
}

impl FitnessThresholds {
    /// Whether `fitness` passes.
    pub fn accepts(&self, fitness: &Fitness) -> bool {
        fitness.mean_residual <= self.max_mean_residual
            && fitness.inlier_ratio >= self.min_inlier_ratio
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn statistics_and_acceptance() {
        let f = Fitness::new(&[0.05, 0.15, 0.4], 4, 0.2);
        assert_eq!(f.correspondences, 3);
        assert!((f.mean_residual - 0.2).abs() < 1e-12);
        assert_eq!(f.inlier_ratio, 0.5);
        let t = FitnessThresholds::default();
        assert!(!t.accepts(&f));
        assert!(t.accepts(&Fitness::new(&[0.05, 0.02, 0.1], 4, 0.2)));
        assert!(!t.accepts(&Fitness::new(&[], 4, 0.2)));
    }
}
