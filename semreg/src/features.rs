//! F-LOAM feature extraction: per-ring smoothness, then per sector the sharpest points as
//! edges and the rest as surfaces, each with its label.

use crate::cloud::LabelledCloud;
use crate::rings::Rings;
use serde::{Deserialize, Serialize};

/// Settings of feature extraction (F-LOAM's values by default).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FeatureConfig {
    /// Neighbours on each side in the smoothness sum.
    pub half_window: usize,
    /// Rings with fewer points are skipped.
    pub min_ring_points: usize,
    /// Sectors per ring, each picking its own features.
    pub sectors: usize,
    /// Edges picked per sector at most.
    pub edges_per_sector: usize,
    /// Smoothness above which a point may be an edge (and at or below which it is flat).
    pub edge_threshold: f32,
    /// Squared gap (m²) between consecutive points below which a picked point's neighbours
    /// are excluded from further picks.
    pub neighbour_gap_sq: f32,
    /// Voxel (m) of the edge points handed to registration.
    pub edge_voxel: f32,
    /// Voxel (m) of the surface points handed to registration.
    pub surface_voxel: f32,
}

impl Default for FeatureConfig {
    /// F-LOAM: 5 neighbours a side, 131-point rings, 6 sectors, 20 edges a sector above
    /// smoothness 0.1; edges kept on a 0.4 m grid, surfaces on 0.8 m.
    fn default() -> Self {
        FeatureConfig {
            half_window: 5,
            min_ring_points: 131,
            sectors: 6,
            edges_per_sector: 20,
            edge_threshold: 0.1,
            neighbour_gap_sq: 0.05,
            edge_voxel: 0.4,
            surface_voxel: 0.8,
        }
    }
}

/// The features of one scan, in its sensor frame.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Features {
    /// Edge (line-like) points.
    pub edges: LabelledCloud,
    /// Surface (plane-like) points.
    pub surfaces: LabelledCloud,
}

impl Features {
    /// The features moved by `pose`.
    pub fn transformed(&self, pose: &crate::math::Iso3) -> Features {
        Features {
            edges: self.edges.transformed(pose),
            surfaces: self.surfaces.transformed(pose),
        }
    }

    /// Appends the features of `other`.
    pub fn extend(&mut self, other: &Features) {
        self.edges.extend(&other.edges);
        self.surfaces.extend(&other.surfaces);
    }
}

/// Extracts edge and surface features from a scan's rings, downsampled as `config` says.
pub fn extract_features(rings: &Rings, config: &FeatureConfig) -> Features {
    let mut raw = Features::default();
    let mut smoothness = Vec::new();
    let mut order = Vec::new();
    let mut picked = Vec::new();
    for (points, labels) in rings.points.iter().zip(&rings.labels) {
        let w = config.half_window;
        if points.len() < config.min_ring_points.max(2 * w + 1) {
            continue;
        }
        ring_smoothness(points, w, &mut smoothness);
        picked.clear();
        picked.resize(points.len(), false);
        // Points w..n-w have a smoothness; split them into sectors.
        let inner = points.len() - 2 * w;
        let sectors = config.sectors.max(1);
        for s in 0..sectors {
            let start = w + inner * s / sectors;
            let end = w + inner * (s + 1) / sectors;
            // Edge candidates, the sharpest first (only these need sorting).
            order.clear();
            order.extend((start..end).filter(|&i| smoothness[i] > config.edge_threshold));
            order.sort_unstable_by(|&a, &b| smoothness[b].total_cmp(&smoothness[a]));
            let mut edges = 0;
            for &i in &order {
                if edges >= config.edges_per_sector {
                    break;
                }
                if picked[i] {
                    continue;
                }
                edges += 1;
                raw.edges.push(points[i], labels[i]);
                mark_neighbours(points, i, w, config.neighbour_gap_sq, &mut picked);
            }
            for i in start..end {
                if !picked[i] {
                    raw.surfaces.push(points[i], labels[i]);
                }
            }
        }
    }
    Features {
        edges: raw.edges.voxel_downsampled(config.edge_voxel),
        surfaces: raw.surfaces.voxel_downsampled(config.surface_voxel),
    }
}

/// F-LOAM's smoothness of each point: the squared norm of the sum of its `w` neighbours on
/// each side minus `2w` times the point (0 for the first and last `w` points).
fn ring_smoothness(points: &[[f32; 3]], w: usize, out: &mut Vec<f32>) {
    out.clear();
    out.resize(points.len(), 0.0);
    let n = points.len();
    // A running window sum over points j-w ..= j+w.
    let mut sum = [0.0f32; 3];
    for p in &points[..2 * w + 1] {
        for k in 0..3 {
            sum[k] += p[k];
        }
    }
    let scale = (2 * w + 1) as f32;
    for j in w..n - w {
        if j > w {
            for k in 0..3 {
                sum[k] += points[j + w][k] - points[j - w - 1][k];
            }
        }
        let d: [f32; 3] = std::array::from_fn(|k| sum[k] - scale * points[j][k]);
        out[j] = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    }
}

/// Marks `i` and its neighbours within `w` on each side as picked, stopping at a gap.
fn mark_neighbours(points: &[[f32; 3]], i: usize, w: usize, gap_sq: f32, picked: &mut [bool]) {
    picked[i] = true;
    let gap = |a: &[f32; 3], b: &[f32; 3]| {
        (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2) > gap_sq
    };
    for k in i + 1..=(i + w).min(points.len() - 1) {
        if gap(&points[k], &points[k - 1]) {
            break;
        }
        picked[k] = true;
    }
    for k in (i.saturating_sub(w)..i).rev() {
        if gap(&points[k], &points[k + 1]) {
            break;
        }
        picked[k] = true;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A ring sweeping two perpendicular walls (x = 10 and y = 10) meeting at a corner.
    fn corner_ring() -> Rings {
        let mut points = Vec::new();
        for i in 0..200 {
            points.push([10.0, -10.0 + i as f32 * 0.1, 0.0]);
        }
        for i in 1..200 {
            points.push([10.0 - i as f32 * 0.1, 10.0, 0.0]);
        }
        let labels = vec![13; points.len()];
        Rings {
            points: vec![points],
            labels: vec![labels],
        }
    }

    #[test]
    fn smoothness_is_zero_on_a_straight_line_and_large_at_a_corner() {
        let ring = &corner_ring().points[0];
        let mut s = Vec::new();
        ring_smoothness(ring, 5, &mut s);
        assert!(s[50] < 1e-6, "{}", s[50]);
        let corner = (0..ring.len())
            .max_by(|&a, &b| s[a].total_cmp(&s[b]))
            .unwrap();
        assert!((199..=200).contains(&corner), "{corner}");
        // Direct sum at the corner, as F-LOAM writes it.
        let j = 199;
        let d: Vec<f32> = (0..3)
            .map(|k| {
                (1..=5)
                    .map(|o| ring[j - o][k] + ring[j + o][k])
                    .sum::<f32>()
                    - 10.0 * ring[j][k]
            })
            .collect();
        let direct = d.iter().map(|v| v * v).sum::<f32>();
        assert!((s[j] - direct).abs() < 1e-3 * direct.max(1.0));
    }

    #[test]
    fn the_corner_is_an_edge_and_the_walls_are_surfaces() {
        let config = FeatureConfig {
            edge_voxel: 0.01,
            surface_voxel: 0.01,
            ..FeatureConfig::default()
        };
        let f = extract_features(&corner_ring(), &config);
        assert!(
            !f.edges.is_empty() && f.edges.len() <= 6,
            "{}",
            f.edges.len()
        );
        for e in &f.edges.points {
            assert!(
                (e[0] - 10.0).abs() < 0.45 && (e[1] - 10.0).abs() < 0.45,
                "{e:?}"
            );
        }
        assert!(f.surfaces.len() > 350);
        assert!(f.surfaces.labels.iter().all(|&l| l == 13));
    }
}
