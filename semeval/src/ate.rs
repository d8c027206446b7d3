//! Absolute trajectory error: the RMSE of position differences after a rigid (SE(3)) Umeyama
//! alignment of the estimate to the reference, as `evo_ape kitti REF EST --align` reports it
//! (translation part, metres).

use crate::Result;
use nalgebra::{Matrix3, Vector3};
use semgraph::math::Iso3;
use serde::{Deserialize, Serialize};

/// How the estimate is aligned to the reference before the error is taken.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Alignment {
    /// Compared as they are (both start in the same frame).
    None,
    /// The rotation and translation that best fit the positions (Umeyama, no scale).
    Se3,
}

/// Statistics of the position errors of a trajectory.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct AteReport {
    /// Root mean square error (m): the ATE.
    pub rmse: f64,
    /// Mean error (m).
    pub mean: f64,
    /// Median error (m).
    pub median: f64,
    /// Largest error (m).
    pub max: f64,
    /// Poses compared.
    pub poses: usize,
}

/// The rigid transform `T` minimising `Σ |dst_i - T src_i|²` (Umeyama 1991, scale fixed at
/// 1, reflections excluded); `None` for fewer than 3 points.
pub fn umeyama_se3(src: &[Vector3<f64>], dst: &[Vector3<f64>]) -> Option<Iso3> {
    let n = src.len().min(dst.len());
    if n < 3 {
        return None;
    }
    let mean = |v: &[Vector3<f64>]| v[..n].iter().sum::<Vector3<f64>>() / n as f64;
    let (ms, md) = (mean(src), mean(dst));
    let sigma: Matrix3<f64> = (0..n)
        .map(|i| (dst[i] - md) * (src[i] - ms).transpose())
        .sum::<Matrix3<f64>>()
        / n as f64;
    let svd = sigma.svd(true, true);
    let (u, v_t) = (svd.u?, svd.v_t?);
    let mut s = Matrix3::identity();
    if (u * v_t).determinant() < 0.0 {
        s[(2, 2)] = -1.0;
    }
    let r = u * s * v_t;
    let rotation = nalgebra::UnitQuaternion::from_matrix(&r);
    let t = md - rotation * ms;
    Some(Iso3::from_parts(t.into(), rotation))
}

/// The ATE of `estimate` against `reference` (pose `i` with pose `i`).
///
/// # Errors
/// [`crate::Error::Graph`] (`Invalid`) when the lengths differ or, with alignment, there are
/// fewer than 3 poses.
///
/// ```
/// use semeval::ate::{Alignment, ate};
/// use semgraph::math::Iso3;
/// let reference: Vec<Iso3> = (0..10).map(|i| Iso3::translation(i as f64, 0.0, 0.0)).collect();
/// // The same path, rotated and shifted: aligned, its error is zero.
/// let moved = Iso3::new(nalgebra::Vector3::new(5.0, -2.0, 1.0), nalgebra::Vector3::new(0.0, 0.0, 0.7));
/// let estimate: Vec<Iso3> = reference.iter().map(|p| moved * p).collect();
/// assert!(ate(&estimate, &reference, Alignment::Se3).unwrap().rmse < 1e-9);
/// assert!(ate(&estimate, &reference, Alignment::None).unwrap().rmse > 1.0);
/// ```
pub fn ate(estimate: &[Iso3], reference: &[Iso3], alignment: Alignment) -> Result<AteReport> {
    let invalid = |reason: String| {
        crate::Error::Graph(semgraph::Error::Invalid {
            context: "ATE".into(),
            reason,
        })
    };
    if estimate.len() != reference.len() || estimate.is_empty() {
        return Err(invalid(format!(
            "{} estimated poses for {} reference poses",
            estimate.len(),
            reference.len()
        )));
    }
    let positions = |poses: &[Iso3]| -> Vec<Vector3<f64>> {
        poses.iter().map(|p| p.translation.vector).collect()
    };
    let (est, reference) = (positions(estimate), positions(reference));
    let align = match alignment {
        Alignment::None => Iso3::identity(),
        Alignment::Se3 => umeyama_se3(&est, &reference)
            .ok_or_else(|| invalid(format!("{} poses are too few to align", est.len())))?,
    };
    let mut errors: Vec<f64> = est
        .iter()
        .zip(&reference)
        .map(|(e, r)| (r - align.transform_vector(e) - align.translation.vector).norm())
        .collect();
    let n = errors.len() as f64;
    let rmse = (errors.iter().map(|e| e * e).sum::<f64>() / n).sqrt();
    let mean = errors.iter().sum::<f64>() / n;
    errors.sort_by(f64::total_cmp);
    let mid = errors.len() / 2;
    let median = if errors.len().is_multiple_of(2) {
        0.5 * (errors[mid - 1] + errors[mid])
    } else {
        errors[mid]
    };
    Ok(AteReport {
        rmse,
        mean,
        median,
        max: errors[errors.len() - 1],
        poses: errors.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn umeyama_recovers_a_known_rigid_transform() {
        let src: Vec<Vector3<f64>> = (0..20)
            .map(|i| {
                let t = i as f64 * 0.5;
                Vector3::new(t.cos() * 10.0, t.sin() * 7.0, 0.1 * t)
            })
            .collect();
        let truth = Iso3::new(Vector3::new(3.0, -1.0, 2.0), Vector3::new(0.1, -0.2, 1.3));
        let dst: Vec<Vector3<f64>> = src
            .iter()
            .map(|p| truth * nalgebra::Point3::from(*p))
            .map(|p| p.coords)
            .collect();
        let found = umeyama_se3(&src, &dst).unwrap();
        assert!(
            (found.to_homogeneous() - truth.to_homogeneous())
                .abs()
                .max()
                < 1e-9
        );
    }

    #[test]
    fn ate_of_a_constant_offset_and_a_bad_length() {
        let reference: Vec<Iso3> = (0..4)
            .map(|i| Iso3::translation(i as f64, (i * i) as f64, 0.0))
            .collect();
        // Errors 0, 0, 0, 2 without alignment: RMSE sqrt(4 / 4) = 1, median 0, max 2.
        let mut estimate = reference.clone();
        estimate[3] = Iso3::translation(3.0, 9.0, 2.0);
        let r = ate(&estimate, &reference, Alignment::None).unwrap();
        assert_eq!(
            (r.rmse, r.mean, r.median, r.max, r.poses),
            (1.0, 0.5, 0.0, 2.0, 4)
        );
        // Aligned, the error does not depend on where the estimate's frame is: a rigid move
        // of the whole estimate leaves it as it was, and moves the reference itself to 0.
        let moved = |poses: &[Iso3]| -> Vec<Iso3> {
            let frame = Iso3::new(Vector3::new(5.0, -2.0, 1.0), Vector3::new(0.1, -0.2, 0.7));
            poses.iter().map(|p| frame * p).collect()
        };
        let aligned = ate(&estimate, &reference, Alignment::Se3).unwrap().rmse;
        let aligned_moved = ate(&moved(&estimate), &reference, Alignment::Se3)
            .unwrap()
            .rmse;
        assert!(
            (aligned - aligned_moved).abs() < 1e-9,
            "{aligned} {aligned_moved}"
        );
        assert!(
            ate(&moved(&reference), &reference, Alignment::Se3)
                .unwrap()
                .rmse
                < 1e-9
        );
        // And no worse than the best shift alone (the mean offset, 0.5 m up): sqrt(0.75).
        assert!(aligned <= 0.75f64.sqrt() + 1e-12, "{aligned}");
        assert!(ate(&estimate[..3], &reference, Alignment::None).is_err());
    }
}
