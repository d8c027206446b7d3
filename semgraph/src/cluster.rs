//! Euclidean clustering: connected components of the "closer than the tolerance" relation.
//!
//! The result is the same as PCL's `EuclideanClusterExtraction` (which the paper's pipeline
//! uses), computed without one radius query per point: points are binned into cubic cells of
//! side `tolerance / sqrt(3)`, so all points of a cell are connected; two neighbouring cells are
//! joined as soon as one pair of their points is within the tolerance (only points within reach
//! of the other cell's box are tried). Cells already in one component are never tested, so in
//! dense regions almost every test succeeds on its first points.

use crate::cells::{CellKey, Cells, aabb_distance_sq, point_aabb_distance_sq};
use crate::math::is_finite_point;
use serde::{Deserialize, Serialize};

/// Parameters of Euclidean clustering.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ClusterParams {
    /// Points closer than this (metres) belong to the same cluster.
    pub tolerance: f32,
    /// Clusters with fewer points are dropped.
    pub min_points: usize,
    /// Clusters with more points are dropped (as PCL does).
    pub max_points: usize,
}

/// The smallest cluster tolerance, in metres. Points are binned into cells of side
/// `tolerance / sqrt(3)` with `i32` keys: at 1 mm the keys stay exact for coordinates within
/// ±1,200 km, while a tolerance of 1e-10 m saturates them 0.1 mm from the sensor, and the
/// clusters collapse.
pub const MIN_CLUSTER_TOLERANCE: f32 = 1e-3;

impl ClusterParams {
    /// Checks that the parameters make sense.
    pub(crate) fn validate(&self) -> Result<(), String> {
        if !(self.tolerance.is_finite() && self.tolerance >= MIN_CLUSTER_TOLERANCE) {
            return Err(format!(
                "cluster tolerance {} m must be a finite number of at least {MIN_CLUSTER_TOLERANCE} m",
                self.tolerance
            ));
        }
        if self.min_points > self.max_points {
            return Err(format!(
                "min_points {} > max_points {}",
                self.min_points, self.max_points
            ));
        }
        Ok(())
    }
}

/// Splits `points` into Euclidean clusters and returns each cluster's point indices.
///
/// Clusters are ordered by their smallest point index, and indices within a cluster ascend.
/// Clusters outside `[min_points, max_points]` are dropped. A point that is not finite
/// belongs to no cluster.
///
/// ```
/// use semgraph::{euclidean_clusters, ClusterParams};
/// let points = [[0.0, 0.0, 0.0], [0.4, 0.0, 0.0], [5.0, 0.0, 0.0], [0.8, 0.0, 0.0]];
/// let params = ClusterParams { tolerance: 0.5, min_points: 1, max_points: 100 };
/// assert_eq!(euclidean_clusters(&points, &params), vec![vec![0, 1, 3], vec![2]]);
/// ```
pub fn euclidean_clusters(points: &[[f32; 3]], params: &ClusterParams) -> Vec<Vec<u32>> {
    if points.iter().all(is_finite_point) {
        return clusters_of_finite(points, params);
    }
    // Cluster the finite points, then name them by their index in `points` (an ascending
    // map, so the order of clusters and within them is kept).
    let kept: Vec<u32> = (0..points.len() as u32)
        .filter(|&i| is_finite_point(&points[i as usize]))
        .collect();
    let finite_points: Vec<[f32; 3]> = kept.iter().map(|&i| points[i as usize]).collect();
    clusters_of_finite(&finite_points, params)
        .into_iter()
        .map(|cluster| cluster.into_iter().map(|k| kept[k as usize]).collect())
        .collect()
}

/// [`euclidean_clusters`] of points that are all finite.
fn clusters_of_finite(points: &[[f32; 3]], params: &ClusterParams) -> Vec<Vec<u32>> {
    let tol = params.tolerance;
    // Slightly below tol / sqrt(3) so that rounding never makes a cell's diagonal exceed tol.
    let side = tol / 3f32.sqrt() * (1.0 - 1e-5);
    let reach = (tol / side).ceil() as i32;
    let binned = Cells::new(points, side, reach);
    let cells = &binned.cells;

    let offsets = neighbour_offsets(reach, side, tol);
    let mut components = UnionFind::new(cells.len());
    let tol_sq = tol * tol;
    binned.for_each_neighbour(&offsets, |a, b| {
        let (cell_a, cell_b) = (&cells[a], &cells[b]);
        if components.find(a) == components.find(b)
            || aabb_distance_sq(&cell_a.bounds, &cell_b.bounds) > tol_sq
        {
            return;
        }
        let linked = (cell_a.start..cell_a.end).any(|k| {
            let p = binned.point(k);
            point_aabb_distance_sq(&p, &cell_b.bounds) <= tol_sq
                && binned.nearest_sq(p, cell_b, tol_sq) <= tol_sq
        });
        if linked {
            components.union(a, b);
        }
    });

    // Members in input order, clusters in the order of their first point: no sorting.
    let root_of_cell: Vec<usize> = (0..cells.len()).map(|c| components.find(c)).collect();
    let mut size_of_root = vec![0usize; cells.len()];
    for (cell, &root) in cells.iter().zip(&root_of_cell) {
        size_of_root[root] += cell.end - cell.start;
    }
    let mut cluster_of_root = vec![usize::MAX; cells.len()];
    let mut members: Vec<Vec<u32>> = Vec::new();
    for (i, &cell) in binned.cell_of_point.iter().enumerate() {
        let root = root_of_cell[cell as usize];
        if cluster_of_root[root] == usize::MAX {
            cluster_of_root[root] = members.len();
            members.push(Vec::with_capacity(size_of_root[root]));
        }
        members[cluster_of_root[root]].push(i as u32);
    }
    members.retain(|m| (params.min_points..=params.max_points).contains(&m.len()));
    members
}

/// Cell offsets (one of each +/- pair) whose cells can hold points within `tol`.
fn neighbour_offsets(reach: i32, side: f32, tol: f32) -> Vec<CellKey> {
    let mut offsets = Vec::new();
    for dx in -reach..=reach {
        for dy in -reach..=reach {
            for dz in -reach..=reach {
                if [dx, dy, dz] <= [0, 0, 0] {
                    continue; // the cell itself, or the mirror of an offset kept
                }
                let gap = |d: i32| ((d.abs() - 1).max(0) as f32) * side;
                if gap(dx).powi(2) + gap(dy).powi(2) + gap(dz).powi(2) <= tol * tol {
                    offsets.push([dx, dy, dz]);
                }
            }
        }
    }
    offsets
}

/// Disjoint sets with path halving.
struct UnionFind {
    parent: Vec<usize>,
}

impl UnionFind {
    fn new(n: usize) -> Self {
        UnionFind {
            parent: (0..n).collect(),
        }
    }

    fn find(&mut self, mut x: usize) -> usize {
        while self.parent[x] != x {
            self.parent[x] = self.parent[self.parent[x]];
            x = self.parent[x];
        }
        x
    }

    fn union(&mut self, a: usize, b: usize) {
        let (ra, rb) = (self.find(a), self.find(b));
        self.parent[ra.max(rb)] = ra.min(rb);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use std::collections::HashMap;

    /// Connected components by brute force over all pairs: the definition.
    fn brute_force(points: &[[f32; 3]], tol: f32) -> Vec<Vec<u32>> {
        let mut uf = UnionFind::new(points.len());
        for i in 0..points.len() {
            for j in i + 1..points.len() {
                let d: f32 = (0..3).map(|k| (points[i][k] - points[j][k]).powi(2)).sum();
                if d <= tol * tol {
                    uf.union(i, j);
                }
            }
        }
        let mut groups: HashMap<usize, Vec<u32>> = HashMap::new();
        for i in 0..points.len() {
            groups.entry(uf.find(i)).or_default().push(i as u32);
        }
        let mut out: Vec<_> = groups.into_values().collect();
        out.sort_unstable_by_key(|g| g[0]);
        out
    }

    #[test]
    fn matches_brute_force_on_random_clouds() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for (n, tol) in [(300, 0.5f32), (500, 2.0), (400, 0.2), (50, 10.0)] {
            let points: Vec<[f32; 3]> = (0..n)
                .map(|_| {
                    [
                        rng.random_range(-8.0..8.0),
                        rng.random_range(-8.0..8.0),
                        rng.random_range(-1.0..1.0),
                    ]
                })
                .collect();
            let params = ClusterParams {
                tolerance: tol,
                min_points: 1,
                max_points: usize::MAX,
            };
            assert_eq!(
                euclidean_clusters(&points, &params),
                brute_force(&points, tol),
                "n={n} tol={tol}"
            );
        }
    }

    #[test]
    fn matches_brute_force_on_far_apart_clumps() {
        // Clumps a kilometre apart: the box of the cells is far too large for an array, so
        // the cells are found through the hash map.
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
        let points: Vec<[f32; 3]> = (0..400)
            .map(|i| {
                let centre = [-1000.0, 0.0, 1000.0][i % 3];
                [
                    centre + rng.random_range(-1.5..1.5),
                    rng.random_range(-1.5..1.5),
                    centre + rng.random_range(-0.5..0.5),
                ]
            })
            .collect();
        let params = ClusterParams {
            tolerance: 0.3,
            min_points: 1,
            max_points: usize::MAX,
        };
        let side = 0.3 / 3f32.sqrt();
        assert_eq!(Cells::new(&points, side, 2).index_kind(), "sparse");
        assert_eq!(
            euclidean_clusters(&points, &params),
            brute_force(&points, 0.3)
        );
    }

    #[test]
    fn size_limits_drop_clusters() {
        let mut points: Vec<[f32; 3]> = (0..10).map(|i| [i as f32 * 0.1, 0.0, 0.0]).collect();
        points.extend((0..3).map(|i| [50.0 + i as f32 * 0.1, 0.0, 0.0]));
        let params = ClusterParams {
            tolerance: 0.15,
            min_points: 5,
            max_points: 100,
        };
        assert_eq!(
            euclidean_clusters(&points, &params),
            vec![(0..10).collect::<Vec<u32>>()]
        );
        let params = ClusterParams {
            tolerance: 0.15,
            min_points: 1,
            max_points: 5,
        };
        assert_eq!(euclidean_clusters(&points, &params), vec![vec![10, 11, 12]]);
    }

    #[test]
    fn empty_input_gives_no_clusters() {
        let params = ClusterParams {
            tolerance: 1.0,
            min_points: 1,
            max_points: 10,
        };
        assert!(euclidean_clusters(&[], &params).is_empty());
    }
}
