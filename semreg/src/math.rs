//! Geometry aliases and the SE(3) / SO(3) maps used by registration and the pose graph.
//!
//! Tangent vectors are ordered translation first, rotation second: `[ρ; φ]`. Poses are
//! perturbed on the left in registration (`T ← exp(δ) T`) and on the right in the pose graph
//! (`T ← T exp(δ)`).

use nalgebra::{Matrix3, Matrix6, Translation3, UnitQuaternion, Vector3, Vector6};

/// A rigid transform in double precision.
pub type Iso3 = semgraph::math::Iso3;
/// A 3-vector in double precision.
pub type Vec3 = Vector3<f64>;
/// A tangent vector of SE(3), `[translation; rotation]`.
pub type Vec6 = Vector6<f64>;
/// A 3x3 matrix in double precision.
pub type Mat3 = Matrix3<f64>;
/// A 6x6 matrix (information matrices, normal equations).
pub type Mat6 = Matrix6<f64>;

/// The skew-symmetric matrix `[v]×` with `[v]× w = v × w`.
pub fn skew(v: &Vec3) -> Mat3 {
    Mat3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// The pose `exp(δ)` of a tangent vector, with the rotation vector `φ` and the translation
/// `ρ` applied as an isometry (translation not mixed with the rotation, as in the
/// decoupled parameterisation of LOAM-style solvers).
pub fn exp(delta: &Vec6) -> Iso3 {
    let rho = Vec3::new(delta[0], delta[1], delta[2]);
    let phi = Vec3::new(delta[3], delta[4], delta[5]);
    Iso3::from_parts(
        Translation3::from(rho),
        UnitQuaternion::from_scaled_axis(phi),
    )
}

/// The tangent vector `[t; θ]` of a pose: its translation and its rotation vector.
pub fn log(pose: &Iso3) -> Vec6 {
    let t = pose.translation.vector;
    let r = pose.rotation.scaled_axis();
    Vec6::new(t.x, t.y, t.z, r.x, r.y, r.z)
}

/// The adjoint of a pose acting on `[ρ; φ]`: `exp(Ad(T) δ) = T exp(δ) T⁻¹` to first order.
pub fn adjoint(pose: &Iso3) -> Mat6 {
    let r = pose.rotation.to_rotation_matrix().into_inner();
    let t = pose.translation.vector;
    let mut ad = Mat6::zeros();
    ad.fixed_view_mut::<3, 3>(0, 0).copy_from(&r);
    ad.fixed_view_mut::<3, 3>(0, 3).copy_from(&(skew(&t) * r));
    ad.fixed_view_mut::<3, 3>(3, 3).copy_from(&r);
    ad
}

/// The inverse of the right Jacobian of SO(3) at rotation vector `theta`:
/// `Log(R exp(φ)) ≈ Log(R) + Jr⁻¹(Log R) φ`.
pub fn so3_right_jacobian_inverse(theta: &Vec3) -> Mat3 {
    let angle = theta.norm();
    let k = skew(theta);
    if angle < 1e-6 {
        return Mat3::identity() + 0.5 * k;
    }
    // (1 + cos θ) / sin θ = cot(θ/2), stable up to θ = π.
    let coefficient = 1.0 / (angle * angle) - 1.0 / (2.0 * angle * (0.5 * angle).tan());
    Mat3::identity() + 0.5 * k + coefficient * k * k
}

/// The pose with its quaternion scaled back to unit length.
///
/// nalgebra composes unit quaternions without renormalising, and the norm error of a chain
/// of products can grow geometrically (the constant-velocity prediction `T₁ T₀⁻¹ T₁`
/// squares it each frame): renormalise every pose that is fed back into such a chain.
pub fn renormalized(mut pose: Iso3) -> Iso3 {
    pose.rotation.renormalize();
    pose
}

/// Translation distance and rotation angle (radians) between two poses.
pub fn pose_difference(a: &Iso3, b: &Iso3) -> (f64, f64) {
    let d = a.inverse() * b;
    (d.translation.vector.norm(), d.rotation.angle())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exp_and_log_are_inverse() {
        let delta = Vec6::new(0.3, -1.0, 2.0, 0.2, -0.4, 0.1);
        assert!((log(&exp(&delta)) - delta).norm() < 1e-12);
    }

    #[test]
    fn adjoint_moves_a_perturbation_across_a_pose() {
        let pose = exp(&Vec6::new(1.0, 2.0, -0.5, 0.3, 0.2, -0.7));
        let small = Vec6::new(1e-4, -2e-4, 3e-4, 2e-4, 1e-4, -1e-4);
        // T exp(δ) T⁻¹ vs exp(Ad δ): equal to first order.
        let lhs = pose * exp(&small) * pose.inverse();
        let rhs = exp(&(adjoint(&pose) * small));
        let (dt, dr) = pose_difference(&lhs, &rhs);
        assert!(dt < 1e-6 && dr < 1e-6, "{dt} {dr}");
    }

    #[test]
    fn right_jacobian_inverse_matches_finite_differences() {
        let theta = Vec3::new(0.4, -0.9, 0.6);
        let r = UnitQuaternion::from_scaled_axis(theta);
        let jr_inv = so3_right_jacobian_inverse(&theta);
        for axis in 0..3 {
            let mut phi = Vec3::zeros();
            phi[axis] = 1e-6;
            let moved = (r * UnitQuaternion::from_scaled_axis(phi)).scaled_axis();
            let numeric = (moved - theta) / 1e-6;
            assert!((numeric - jr_inv.column(axis)).norm() < 1e-5, "axis {axis}");
        }
    }
}
