//! Fast Point Feature Histograms (Rusu et al., 2009) of a node, for the paper's geometry
//! ablation: one 33-bin FPFH at the node's centroid, with the neighbourhood radius set to the
//! farthest point (so every point of the node is a neighbour) and normals from 30 neighbours.
//!
//! The node's points are first reduced to one per 0.25 m voxel (their centroid), as Open3D's
//! FPFH pipelines downsample before estimating normals: a 20,000-point building then costs
//! what a few thousand points cost, and the descriptor no longer depends on how densely the
//! sensor sampled the object. The neighbours' own SPFHs use their 30 nearest neighbours (the
//! normal neighbourhood), which keeps the cost linear in the number of voxels.

use crate::math::{Point3, Vector3};
use crate::voxel::voxel_centroids;
use kiddo::{ImmutableKdTree, SquaredEuclidean};
use nalgebra::{Matrix3, SymmetricEigen};
use std::num::NonZeroUsize;

/// Length of an FPFH descriptor: 11 bins for each of the three pair angles.
pub const FPFH_LEN: usize = 33;
const BINS: usize = 11;
const NORMAL_NEIGHBOURS: usize = 30;
/// Edge of the voxels the points are reduced to, in metres.
pub const FPFH_VOXEL: f32 = 0.25;

/// The FPFH of `points` at `keypoint` (usually their centroid), on their [`FPFH_VOXEL`]
/// centroids. Normals are oriented towards the sensor at the origin. Fewer than three voxels
/// give an all-zero descriptor.
pub fn fpfh_descriptor(points: &[[f32; 3]], keypoint: &Point3) -> [f32; FPFH_LEN] {
    let mut out = [0.0; FPFH_LEN];
    let points: Vec<[f32; 3]> = voxel_centroids(points.iter().map(|&p| (p, ())), FPFH_VOXEL)
        .into_iter()
        .map(|(p, ())| p)
        .collect();
    let Ok(tree) = ImmutableKdTree::<f32, 3>::new_from_slice(&points) else {
        return out;
    };
    if points.len() < 3 {
        return out;
    }
    let k = NonZeroUsize::new(NORMAL_NEIGHBOURS.min(points.len())).unwrap_or(NonZeroUsize::MIN);
    let neighbours: Vec<Vec<usize>> = points
        .iter()
        .map(|p| {
            let found = tree
                .query(p)
                .nearest_n::<SquaredEuclidean<f32>>(k)
                .execute();
            found.iter().map(|n| n.item as usize).collect()
        })
        .collect();
    let pts: Vec<Vector3> = points
        .iter()
        .map(|p| Vector3::new(p[0], p[1], p[2]))
        .collect();
    let normals: Vec<Vector3> = (0..pts.len())
        .map(|i| oriented_normal(neighbours[i].iter().map(|&j| pts[j]), pts[i]))
        .collect();
    let kp = keypoint.coords;
    let kp_normal = oriented_normal(pts.iter().copied(), kp);

    // Eq. (4) of Rusu et al.: FPFH(p) = SPFH(p) + 1/k * sum_i SPFH(p_i) / w_i.
    let own = spfh(
        kp,
        kp_normal,
        pts.iter().copied().zip(normals.iter().copied()),
    );
    let mut weighted = [0f32; FPFH_LEN];
    for i in 0..pts.len() {
        let h = spfh(
            pts[i],
            normals[i],
            neighbours[i].iter().map(|&j| (pts[j], normals[j])),
        );
        let w = (pts[i] - kp).norm().max(1e-3);
        for (acc, v) in weighted.iter_mut().zip(h) {
            *acc += v / w;
        }
    }
    let n = pts.len() as f32;
    for b in 0..FPFH_LEN {
        out[b] = own[b] + weighted[b] / n;
    }
    out
}

/// A normal from the covariance of `neighbourhood`, flipped to face the sensor from `at`.
fn oriented_normal(neighbourhood: impl Iterator<Item = Vector3> + Clone, at: Vector3) -> Vector3 {
    let count = neighbourhood.clone().count().max(1) as f32;
    let mean = neighbourhood.clone().fold(Vector3::zeros(), |a, p| a + p) / count;
    let cov = neighbourhood.fold(Matrix3::zeros(), |c, p| {
        c + (p - mean) * (p - mean).transpose()
    });
    let eigen = SymmetricEigen::new(cov);
    let smallest = eigen.eigenvalues.imin();
    let normal: Vector3 = eigen.eigenvectors.column(smallest).into_owned();
    if normal.dot(&(-at)) < 0.0 {
        -normal
    } else {
        normal
    }
}

/// The simplified point feature histogram of `p` against `others`, each sub-histogram
/// summing to 100 (as PCL).
fn spfh(
    p: Vector3,
    n: Vector3,
    others: impl Iterator<Item = (Vector3, Vector3)>,
) -> [f32; FPFH_LEN] {
    let mut h = [0f32; FPFH_LEN];
    let mut count = 0usize;
    let bin =
        |v: f32, lo: f32, hi: f32| (((v - lo) / (hi - lo) * BINS as f32) as usize).min(BINS - 1);
    for (q, m) in others {
        let Some((theta, alpha, phi)) = pair_features(p, n, q, m) else {
            continue;
        };
        h[bin(theta, -std::f32::consts::PI, std::f32::consts::PI)] += 1.0;
        h[BINS + bin(alpha, -1.0, 1.0)] += 1.0;
        h[2 * BINS + bin(phi, -1.0, 1.0)] += 1.0;
        count += 1;
    }
    if count > 0 {
        h.iter_mut().for_each(|v| *v *= 100.0 / count as f32);
    }
    h
}

/// The Darboux-frame angles `(theta, alpha, phi)` of a point pair (PCL's
/// `computePairFeatures`), or `None` for coincident points or degenerate frames.
fn pair_features(p1: Vector3, n1: Vector3, p2: Vector3, n2: Vector3) -> Option<(f32, f32, f32)> {
    let mut d = p2 - p1;
    let len = d.norm();
    if len == 0.0 {
        return None;
    }
    let (a1, a2) = (n1.dot(&d) / len, n2.dot(&d) / len);
    let (u, target, phi) = if a1.abs().acos() > a2.abs().acos() {
        d = -d;
        (n2, n1, -a2)
    } else {
        (n1, n2, a1)
    };
    let v = d.cross(&u);
    let v_norm = v.norm();
    if v_norm == 0.0 {
        return None;
    }
    let v = v / v_norm;
    let w = u.cross(&v);
    Some((w.dot(&target).atan2(u.dot(&target)), v.dot(&target), phi))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sub_histograms_are_normalised_and_shapes_differ() {
        let plane: Vec<[f32; 3]> = (0..400)
            .map(|i| {
                [
                    (i % 20) as f32 * 0.1,
                    (i / 20) as f32 * 0.1,
                    0.01 * ((i * 7) % 3) as f32,
                ]
            })
            .collect();
        let sphere: Vec<[f32; 3]> = (0..400)
            .map(|i| {
                let (t, p) = (i as f32 * 0.37, i as f32 * 0.11);
                [10.0 + t.cos() * p.sin(), t.sin() * p.sin(), p.cos()]
            })
            .collect();
        let centroid = |pts: &[[f32; 3]]| {
            let s = pts
                .iter()
                .fold([0.0; 3], |a, p| [a[0] + p[0], a[1] + p[1], a[2] + p[2]]);
            Point3::new(
                s[0] / pts.len() as f32,
                s[1] / pts.len() as f32,
                s[2] / pts.len() as f32,
            )
        };
        let a = fpfh_descriptor(&plane, &centroid(&plane));
        let b = fpfh_descriptor(&sphere, &centroid(&sphere));
        for h in [a, b] {
            for sub in h.chunks(BINS) {
                // SPFH(kp) sums to 100; the weighted neighbour term adds a positive amount.
                assert!(sub.iter().sum::<f32>() > 100.0 - 1e-3);
            }
        }
        let l1: f32 = a.iter().zip(&b).map(|(x, y)| (x - y).abs()).sum();
        assert!(l1 > 10.0, "a plane and a sphere must differ, L1 = {l1}");
    }

    #[test]
    fn tiny_nodes_give_zeros() {
        assert_eq!(
            fpfh_descriptor(&[[0.0; 3]], &Point3::origin()),
            [0.0; FPFH_LEN]
        );
    }
}
