//! Same-label correspondences: one kd-tree per label over the target's points, and the line
//! or plane that a point's nearest same-label neighbours define.

use crate::cloud::LabelledCloud;
use crate::eigen3::symmetric_eigen3;
use crate::math::{Mat3, Vec3};
use kiddo::{ImmutableKdTree, SquaredEuclidean};
use std::num::NonZeroUsize;

/// A kd-tree per label over a [`LabelledCloud`] (labels without points have none).
pub struct LabelIndex {
    trees: Vec<Option<LabelTree>>,
    len: usize,
}

struct LabelTree {
    tree: ImmutableKdTree<f32, 3>,
    points: Vec<[f32; 3]>,
}

impl LabelIndex {
    /// Indexes `cloud`, one tree per label.
    pub fn new(cloud: &LabelledCloud) -> LabelIndex {
        let mut by_label: Vec<Vec<[f32; 3]>> = Vec::new();
        for (p, &label) in cloud.points.iter().zip(&cloud.labels) {
            let l = usize::from(label);
            if by_label.len() <= l {
                by_label.resize(l + 1, Vec::new());
            }
            by_label[l].push(*p);
        }
        let trees = by_label
            .into_iter()
            .map(|points| {
                // Construction only fails on an empty slice.
                let tree = ImmutableKdTree::new_from_slice(&points).ok()?;
                Some(LabelTree { tree, points })
            })
            .collect();
        LabelIndex {
            trees,
            len: cloud.len(),
        }
    }

    /// Number of indexed points.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether nothing is indexed.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The `K` nearest points of label `label` to `q` when there are `K` of them and the
    /// farthest is within `max_distance_sq` (m²).
    pub fn nearest<const K: usize>(
        &self,
        label: u8,
        q: &[f32; 3],
        max_distance_sq: f32,
    ) -> Option<[Vec3; K]> {
        let tree = self.trees.get(usize::from(label))?.as_ref()?;
        let k = NonZeroUsize::new(K)?;
        // The radius bound prunes the search (and gives fewer than K beyond it).
        let found = tree
            .tree
            .query(q)
            .nearest_n::<SquaredEuclidean<f32>>(k)
            .within(max_distance_sq)
            .execute();
        let mut out = [Vec3::zeros(); K];
        let mut count = 0;
        for (slot, n) in out.iter_mut().zip(found) {
            if n.distance > max_distance_sq {
                return None;
            }
            let p = tree.points[n.item as usize];
            *slot = Vec3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2]));
            count += 1;
        }
        (count == K).then_some(out)
    }
}

/// A line through `point` along the unit vector `direction`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Line {
    /// A point on the line (the neighbours' centroid).
    pub point: Vec3,
    /// Unit direction.
    pub direction: Vec3,
}

/// A plane through `point` with unit `normal`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plane {
    /// A point on the plane (the neighbours' centroid).
    pub point: Vec3,
    /// Unit normal.
    pub normal: Vec3,
}

/// Centroid and the eigen-decomposition of the scatter matrix, eigenvalues ascending.
fn principal_axes(points: &[Vec3]) -> (Vec3, [f64; 3], Mat3) {
    let n = points.len().max(1) as f64;
    let centroid = points.iter().sum::<Vec3>() / n;
    let scatter: Mat3 = points
        .iter()
        .map(|p| (p - centroid) * (p - centroid).transpose())
        .sum();
    let (values, vectors) = symmetric_eigen3(&scatter);
    (centroid, values, vectors)
}

/// Fits a line to neighbours (F-LOAM's test): the dominant axis of their scatter, accepted
/// when its eigenvalue exceeds `dominance` times the next one.
///
/// ```
/// use semreg::fit_line;
/// use nalgebra::Vector3;
/// let pts: Vec<_> = (0..5).map(|i| Vector3::new(1.0, 2.0, i as f64)).collect();
/// let line = fit_line(&pts, 3.0).unwrap();
/// assert!((line.direction.z.abs() - 1.0).abs() < 1e-12);
/// ```
pub fn fit_line(points: &[Vec3], dominance: f64) -> Option<Line> {
    let (point, values, vectors) = principal_axes(points);
    (values[2] > dominance * values[1] && values[2] > 0.0).then(|| Line {
        point,
        direction: vectors.column(2).normalize(),
    })
}

/// Fits a plane to neighbours: the least axis of their scatter, accepted when every
/// neighbour is within `max_offset` metres of it.
///
/// ```
/// use semreg::fit_plane;
/// use nalgebra::Vector3;
/// let pts: Vec<_> = [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0), (0.5, 0.3)]
///     .iter().map(|&(x, y)| Vector3::new(x, y, 3.0)).collect();
/// let plane = fit_plane(&pts, 0.2).unwrap();
/// assert!((plane.normal.z.abs() - 1.0).abs() < 1e-12);
/// ```
pub fn fit_plane(points: &[Vec3], max_offset: f64) -> Option<Plane> {
    let (point, _, vectors) = principal_axes(points);
    let normal = vectors.column(0).normalize();
    let flat = points
        .iter()
        .all(|p| (p - point).dot(&normal).abs() <= max_offset);
    (flat && normal.iter().all(|v| v.is_finite())).then_some(Plane { point, normal })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_fit_is_exact_on_collinear_points_and_rejects_a_blob() {
        let dir = Vec3::new(1.0, -2.0, 0.5).normalize();
        let origin = Vec3::new(3.0, 1.0, -2.0);
        let pts: Vec<Vec3> = [-0.3, 0.1, 0.4, 0.9, 1.3]
            .iter()
            .map(|&s| origin + s * dir)
            .collect();
        let line = fit_line(&pts, 3.0).unwrap();
        assert!(line.direction.cross(&dir).norm() < 1e-9);
        assert!((line.point - origin).cross(&dir).norm() < 1e-9);
        let blob = [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(0.0, 0.0, 1.0),
            Vec3::new(1.0, 1.0, 1.0),
        ];
        assert!(fit_line(&blob, 3.0).is_none());
    }

    #[test]
    fn plane_fit_is_exact_on_coplanar_points_and_rejects_a_bent_patch() {
        let normal = Vec3::new(0.2, 0.3, 1.0).normalize();
        let u = normal.cross(&Vec3::x()).normalize();
        let v = normal.cross(&u);
        let origin = Vec3::new(5.0, -1.0, 2.0);
        let pts: Vec<Vec3> = [(0.0, 0.0), (0.4, 0.1), (-0.3, 0.5), (0.2, -0.6), (0.7, 0.7)]
            .iter()
            .map(|&(a, b)| origin + a * u + b * v)
            .collect();
        let plane = fit_plane(&pts, 0.2).unwrap();
        assert!(plane.normal.cross(&normal).norm() < 1e-9);
        assert!((plane.point - origin).dot(&normal).abs() < 1e-9);
        let mut bent = pts.clone();
        bent[4] += 1.5 * normal;
        assert!(fit_plane(&bent, 0.2).is_none());
    }

    #[test]
    fn neighbours_come_only_from_the_same_label() {
        let mut cloud = LabelledCloud::default();
        for i in 0..5 {
            cloud.push([i as f32 * 0.1, 0.0, 0.0], 1);
            cloud.push([i as f32 * 0.1, 0.05, 0.0], 2);
        }
        let index = LabelIndex::new(&cloud);
        let near = index.nearest::<5>(2, &[0.0, 0.0, 0.0], 1.0).unwrap();
        assert!(near.iter().all(|p| (p.y - 0.05).abs() < 1e-6));
        assert!(index.nearest::<5>(3, &[0.0; 3], 1.0).is_none());
        assert!(index.nearest::<5>(1, &[0.0; 3], 0.01).is_none()); // 5th is 0.4 m away
    }
}
