//! Robust kernels of the pose graph's loop edges.

use serde::{Deserialize, Serialize};

/// How a loop edge's squared Mahalanobis error `χ²` is weighted.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum RobustKernel {
    /// Plain least squares.
    None,
    /// Dynamic covariance scaling (Agarwal et al. 2013), the closed form of switchable
    /// constraints: scale `s = min(1, 2Φ / (Φ + χ²))`, cost `s²χ² + Φ(1 - s)²`.
    Dcs {
        /// The kernel's Φ (in units of χ²).
        phi: f64,
    },
}

impl RobustKernel {
    /// The weight that multiplies the edge's information at error `chi2`.
    pub fn weight(&self, chi2: f64) -> f64 {
        match *self {
            RobustKernel::None => 1.0,
            RobustKernel::Dcs { phi } => {
                let s = (2.0 * phi / (phi + chi2)).min(1.0);
                s * s
            }
        }
    }

    /// The edge's cost at error `chi2`.
    pub fn cost(&self, chi2: f64) -> f64 {
        match *self {
            RobustKernel::None => chi2,
            RobustKernel::Dcs { phi } => {
                let s = (2.0 * phi / (phi + chi2)).min(1.0);
                s * s * chi2 + phi * (1.0 - s) * (1.0 - s)
            }
        }
    }

    /// The same kernel with Φ multiplied by `factor` (for graduated optimisation).
    pub fn scaled(&self, factor: f64) -> RobustKernel {
        match *self {
            RobustKernel::None => RobustKernel::None,
            RobustKernel::Dcs { phi } => RobustKernel::Dcs { phi: phi * factor },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dcs_keeps_small_errors_and_caps_the_cost_of_large_ones() {
        let k = RobustKernel::Dcs { phi: 1.0 };
        assert_eq!(k.weight(0.5), 1.0);
        assert_eq!(k.cost(0.5), 0.5);
        assert!(k.weight(1e4) < 1e-6);
        assert!(k.cost(1e4) < 1.0 + 1e-9);
        assert_eq!(RobustKernel::None.cost(1e4), 1e4);
    }
}
