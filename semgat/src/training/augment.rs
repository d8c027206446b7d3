//! The training augmentation of the released code: six transforms drawn with replacement
//! from six, composed in the drawn order. One composition is drawn per pair; it is applied
//! to the centroids and to the boxes (as two corner points per node) of both graphs, with
//! fresh random parameters at each application, as the released dataset does.
//!
//! Like the released code, the transforms move every column of the input, the zero padding
//! included, and a box is rebuilt from its two transformed corners as they are (the low
//! corner's coordinates go to the `lo` channels even where a rotation or flip made them the
//! larger ones).

use nalgebra::{Matrix3, Rotation3, Vector3};
use rand::Rng;
use rand_distr::StandardNormal;
use semgraph::ModelInput;

/// One transform of a point set (a graph's centroids, or its box corners).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Transform {
    /// With probability 0.5, `x -> -x`.
    Flip,
    /// Rotation about z by an angle uniform in [0, 2 pi).
    Yaw,
    /// Per coordinate, normal noise of sigma 0.01 m clipped to +-0.05 m.
    Jitter,
    /// One factor uniform in [0.8, 1.25].
    Scale,
    /// A small rotation `R = Rz Ry Rx`, per axis normal sigma 0.015 rad clipped to +-0.045.
    RotationPerturbation,
    /// A translation, per axis uniform in [-0.3, 0.3] m.
    Shift,
}

impl Transform {
    /// The six transforms, in the released code's order.
    pub const ALL: [Transform; 6] = [
        Transform::Flip,
        Transform::Yaw,
        Transform::Jitter,
        Transform::Scale,
        Transform::RotationPerturbation,
        Transform::Shift,
    ];

    /// Applies the transform to `points` with parameters drawn from `rng`.
    pub fn apply(self, points: &mut [[f64; 3]], rng: &mut impl Rng) {
        match self {
            Transform::Flip => {
                if rng.random::<f64>() > 0.5 {
                    points.iter_mut().for_each(|p| p[0] = -p[0]);
                }
            }
            Transform::Yaw => {
                let angle = rng.random_range(0.0..std::f64::consts::TAU);
                rotate_rows(
                    points,
                    &Rotation3::from_axis_angle(&Vector3::z_axis(), angle),
                );
            }
            Transform::Jitter => {
                for p in points.iter_mut() {
                    for v in p.iter_mut() {
                        *v += clipped_normal(rng, 0.01, 0.05);
                    }
                }
            }
            Transform::Scale => {
                let factor = rng.random_range(0.8..1.25);
                points.iter_mut().flatten().for_each(|v| *v *= factor);
            }
            Transform::RotationPerturbation => {
                let [ax, ay, az] = [(); 3].map(|_| clipped_normal(rng, 0.015, 0.045));
                let r = Rotation3::from_axis_angle(&Vector3::z_axis(), az)
                    * Rotation3::from_axis_angle(&Vector3::y_axis(), ay)
                    * Rotation3::from_axis_angle(&Vector3::x_axis(), ax);
                rotate_rows(points, &r);
            }
            Transform::Shift => {
                let shift = [(); 3].map(|_| rng.random_range(-0.3..0.3));
                for p in points.iter_mut() {
                    (0..3).for_each(|axis| p[axis] += shift[axis]);
                }
            }
        }
    }
}

/// Normal noise of standard deviation `sigma`, clipped to `[-clip, clip]`.
fn clipped_normal(rng: &mut impl Rng, sigma: f64, clip: f64) -> f64 {
    let z: f64 = rng.sample(StandardNormal);
    (sigma * z).clamp(-clip, clip)
}

/// Each point as a row vector times `r` (`p' = p R`, the released code's `np.dot(p, R)`).
fn rotate_rows(points: &mut [[f64; 3]], r: &Rotation3<f64>) {
    let rt: Matrix3<f64> = r.matrix().transpose();
    for p in points.iter_mut() {
        let q = rt * Vector3::from(*p);
        *p = [q.x, q.y, q.z];
    }
}

/// Six transforms drawn with replacement, applied in the drawn order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Augmentation(pub [Transform; 6]);

impl Augmentation {
    /// Draws a composition.
    pub fn draw(rng: &mut impl Rng) -> Self {
        Augmentation([(); 6].map(|_| Transform::ALL[rng.random_range(0..Transform::ALL.len())]))
    }

    /// Applies the composition to `points`, each transform with fresh parameters.
    pub fn apply(&self, points: &mut [[f64; 3]], rng: &mut impl Rng) {
        self.0.iter().for_each(|t| t.apply(points, rng));
    }

    /// Applies the composition to the centroids of `input`, then (with fresh parameters) to
    /// its boxes as the point set of every low corner followed by every high corner.
    pub fn apply_to_input(&self, input: &mut ModelInput, rng: &mut impl Rng) {
        let n = input.node_num;
        let centroid_rows = [0, 1, 2];
        let mut centroids = gather(&input.centroid, n, &[centroid_rows]);
        self.apply(&mut centroids, rng);
        scatter(&centroids, &mut input.centroid, n, &[centroid_rows]);
        // Bbox rows are x_lo, x_hi, y_lo, y_hi, z_lo, z_hi.
        let corners = [[0, 2, 4], [1, 3, 5]];
        let mut boxes = gather(&input.bbox, n, &corners);
        self.apply(&mut boxes, rng);
        scatter(&boxes, &mut input.bbox, n, &corners);
    }
}

/// Augments the two graphs of a drawn pair with one composition drawn from `rng`.
pub fn augment_pair(first: &mut ModelInput, second: &mut ModelInput, rng: &mut impl Rng) {
    let augmentation = Augmentation::draw(rng);
    augmentation.apply_to_input(first, rng);
    augmentation.apply_to_input(second, rng);
}

/// Points from channel rows (`[channels, n]`): for each row triple of `sets`, the `n`
/// points whose x, y, z are those rows.
fn gather(rows: &[f32], n: usize, sets: &[[usize; 3]]) -> Vec<[f64; 3]> {
    sets.iter()
        .flat_map(|set| (0..n).map(move |col| set.map(|row| f64::from(rows[row * n + col]))))
        .collect()
}

/// The inverse of [`gather`]: writes the points back into the channel rows.
fn scatter(points: &[[f64; 3]], rows: &mut [f32], n: usize, sets: &[[usize; 3]]) {
    for (s, set) in sets.iter().enumerate() {
        for col in 0..n {
            for (axis, &row) in set.iter().enumerate() {
                rows[row * n + col] = points[s * n + col][axis] as f32;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn cloud() -> Vec<[f64; 3]> {
        vec![[1.0, 2.0, 3.0], [-4.0, 0.5, 1.0], [0.0, -3.0, 2.0]]
    }

    fn norm(p: &[f64; 3]) -> f64 {
        p.iter().map(|v| v * v).sum::<f64>().sqrt()
    }

    #[test]
    fn each_transform_keeps_to_its_parameter_range() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let (mut flipped, mut kept) = (0, 0);
        for _ in 0..500 {
            for t in Transform::ALL {
                let before = cloud();
                let mut after = before.clone();
                t.apply(&mut after, &mut rng);
                let pairs = before.iter().zip(&after);
                match t {
                    Transform::Flip => {
                        let all_flipped = pairs.clone().all(|(a, b)| b == &[-a[0], a[1], a[2]]);
                        if all_flipped {
                            flipped += 1;
                        } else {
                            assert_eq!(before, after);
                            kept += 1;
                        }
                    }
                    Transform::Yaw => {
                        for (a, b) in pairs {
                            assert!((a[2] - b[2]).abs() < 1e-12);
                            assert!((a[0].hypot(a[1]) - b[0].hypot(b[1])).abs() < 1e-9);
                        }
                    }
                    Transform::Jitter => {
                        for (a, b) in pairs {
                            assert!((0..3).all(|i| (a[i] - b[i]).abs() <= 0.05));
                        }
                    }
                    Transform::Scale => {
                        let f = norm(&after[0]) / norm(&before[0]);
                        assert!((0.8..=1.25).contains(&f), "{f}");
                        for (a, b) in pairs {
                            assert!((0..3).all(|i| (a[i] * f - b[i]).abs() < 1e-9));
                        }
                    }
                    Transform::RotationPerturbation => {
                        for (a, b) in pairs {
                            assert!((norm(a) - norm(b)).abs() < 1e-9);
                            // Three rotations of at most 0.045 rad move a point by less
                            // than 3 * 0.045 of its length.
                            let moved = norm(&[b[0] - a[0], b[1] - a[1], b[2] - a[2]]);
                            assert!(moved <= 0.135 * norm(a), "{moved}");
                        }
                    }
                    Transform::Shift => {
                        let d: Vec<f64> = (0..3).map(|i| after[0][i] - before[0][i]).collect();
                        assert!(d.iter().all(|v| v.abs() <= 0.3));
                        for (a, b) in pairs {
                            assert!((0..3).all(|i| (b[i] - a[i] - d[i]).abs() < 1e-12));
                        }
                    }
                }
            }
        }
        // A fair coin over 500 throws: both sides come up well over 150 times.
        assert!(
            flipped > 150 && kept > 150,
            "{flipped} flipped, {kept} kept"
        );
    }

    #[test]
    fn yaw_rotates_as_the_row_vector_times_rz() {
        // p R with R = Rz(90 degrees) = [[0, -1, 0], [1, 0, 0], [0, 0, 1]]: (1, 0, 0) -> (0, -1, 0).
        let mut p = [[1.0, 0.0, 5.0]];
        rotate_rows(
            &mut p,
            &Rotation3::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_2),
        );
        assert!((p[0][0]).abs() < 1e-12 && (p[0][1] + 1.0).abs() < 1e-12 && p[0][2] == 5.0);
    }

    #[test]
    fn compositions_draw_with_replacement() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let draws: Vec<Augmentation> = (0..200).map(|_| Augmentation::draw(&mut rng)).collect();
        let repeats = draws
            .iter()
            .filter(|a| {
                let mut t = a.0.to_vec();
                t.sort_by_key(|t| *t as u8);
                t.dedup();
                t.len() < 6
            })
            .count();
        // Six draws from six without repeats happen with probability 6!/6^6 = 1.5%.
        assert!(repeats > 180, "{repeats} of 200 with a repeat");
        for t in Transform::ALL {
            assert!(draws.iter().any(|a| a.0.contains(&t)), "{t:?} never drawn");
        }
    }

    #[test]
    fn boxes_move_as_two_corner_points() {
        let n = 2;
        let mut input = ModelInput {
            node_num: n,
            valid: 1,
            // x_lo, x_hi, y_lo, y_hi, z_lo, z_hi rows; column 1 is padding.
            bbox: vec![1.0, 0.0, 3.0, 0.0, -1.0, 0.0, 2.0, 0.0, -2.0, 0.0, 0.5, 0.0],
            centroid: vec![2.0, 0.0, 0.5, 0.0, -0.75, 0.0],
            one_hot: vec![0.0; 12 * n],
            descriptor: None,
        };
        // A flip that fires (x -> -x) applied to both point sets.
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let flip = Augmentation([Transform::Flip; 6]);
        let before = input.clone();
        loop {
            flip.apply_to_input(&mut input, &mut rng);
            if input.centroid[0] != before.centroid[0] && input.bbox[0] != before.bbox[0] {
                break;
            }
            input = before.clone();
        }
        // x_lo and x_hi are negated in place (not swapped); y and z are untouched.
        assert_eq!(&input.bbox[0..4], &[-1.0, -0.0, -3.0, -0.0]);
        assert_eq!(&input.bbox[4..], &before.bbox[4..]);
        assert_eq!(input.centroid[0], -2.0);
        assert_eq!(&input.centroid[2..], &before.centroid[2..]);
    }
}
