//! The eigen-decomposition of a symmetric 3x3 matrix in closed form (Smith 1961: the
//! eigenvalues from the trigonometric solution of the characteristic cubic, the eigenvectors
//! as cross products of rows of `A - λI`), falling back to nalgebra's iterative solver where
//! two eigenvalues (nearly) coincide. Line and plane fits call it for every correspondence.

use crate::math::{Mat3, Vec3};
use nalgebra::SymmetricEigen;

/// Eigenvalues ascending and the matching unit eigenvectors (columns) of symmetric `a`.
pub fn symmetric_eigen3(a: &Mat3) -> ([f64; 3], Mat3) {
    closed_form(a).unwrap_or_else(|| iterative(a))
}

fn closed_form(a: &Mat3) -> Option<([f64; 3], Mat3)> {
    let off = a[(0, 1)].powi(2) + a[(0, 2)].powi(2) + a[(1, 2)].powi(2);
    let q = a.trace() / 3.0;
    let diag = (a[(0, 0)] - q).powi(2) + (a[(1, 1)] - q).powi(2) + (a[(2, 2)] - q).powi(2);
    let p = ((diag + 2.0 * off) / 6.0).sqrt();
    if !(p > 0.0 && p.is_finite()) {
        return None;
    }
    let b = (a - Mat3::identity() * q) / p;
    let r = (b.determinant() / 2.0).clamp(-1.0, 1.0);
    let phi = r.acos() / 3.0;
    let largest = q + 2.0 * p * phi.cos();
    let smallest = q + 2.0 * p * (phi + 2.0 * std::f64::consts::FRAC_PI_3).cos();
    let middle = 3.0 * q - largest - smallest;
    let v_small = null_vector(a, smallest, p)?;
    let v_large = null_vector(a, largest, p)?;
    let v_middle = v_large.cross(&v_small).try_normalize(1e-12)?;
    Some((
        [smallest, middle, largest],
        Mat3::from_columns(&[v_small, v_middle, v_large]),
    ))
}

/// The unit vector spanning the null space of `a - λI` when it is one-dimensional, from the
/// largest cross product of two of its rows; `None` when no cross product stands out (a
/// repeated eigenvalue, whose eigenvectors span a plane).
fn null_vector(a: &Mat3, lambda: f64, scale: f64) -> Option<Vec3> {
    let m = a - Mat3::identity() * lambda;
    let rows: [Vec3; 3] = std::array::from_fn(|i| m.row(i).transpose());
    let best = [
        rows[0].cross(&rows[1]),
        rows[0].cross(&rows[2]),
        rows[1].cross(&rows[2]),
    ]
    .into_iter()
    .max_by(|x, y| x.norm_squared().total_cmp(&y.norm_squared()))?;
    // The product is about (λ - λ') (λ - λ'') for the other two eigenvalues: below 1e-5
    // scale² a gap is too small for the cubic's roots (accurate to ~1e-16 scale² / gap).
    (best.norm_squared() > 1e-10 * scale.powi(4)).then(|| best.normalize())
}

fn iterative(a: &Mat3) -> ([f64; 3], Mat3) {
    let eigen = SymmetricEigen::new(*a);
    let mut order = [0usize, 1, 2];
    order.sort_by(|&i, &j| eigen.eigenvalues[i].total_cmp(&eigen.eigenvalues[j]));
    (
        order.map(|i| eigen.eigenvalues[i]),
        Mat3::from_columns(&order.map(|i| eigen.eigenvectors.column(i).into_owned())),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// Checks `A v = λ v` for every pair, unit vectors, ascending values, against nalgebra.
    fn check(a: &Mat3) {
        let (values, vectors) = symmetric_eigen3(a);
        let (reference, _) = iterative(a);
        let scale = a.norm().max(1e-300);
        for k in 0..3 {
            let v = vectors.column(k);
            assert!((v.norm() - 1.0).abs() < 1e-9, "{a}");
            assert!((a * v - v * values[k]).norm() < 1e-6 * scale, "{a} {k}");
            assert!((values[k] - reference[k]).abs() < 1e-9 * scale, "{a}");
        }
        assert!(values[0] <= values[1] && values[1] <= values[2]);
    }

    #[test]
    fn matches_the_iterative_solver_on_scatter_matrices() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for _ in 0..2000 {
            // Scatter of 5 points, some nearly on a line or a plane (as neighbours are).
            let squash = [
                rng.random_range(1e-4..1.0),
                rng.random_range(1e-4..1.0),
                1.0,
            ];
            let pts: Vec<Vec3> = (0..5)
                .map(|_| Vec3::from_fn(|i, _| squash[i] * rng.random_range(-1.0..1.0)))
                .collect();
            let c = pts.iter().sum::<Vec3>() / 5.0;
            let a: Mat3 = pts.iter().map(|p| (p - c) * (p - c).transpose()).sum();
            check(&a);
        }
    }

    #[test]
    fn repeated_eigenvalues_fall_back() {
        check(&Mat3::identity());
        check(&Mat3::from_diagonal(&Vec3::new(1.0, 1.0, 5.0)));
        check(&Mat3::from_diagonal(&Vec3::new(0.0, 2.0, 2.0)));
        check(&Mat3::zeros());
    }
}
