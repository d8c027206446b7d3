//! Labelled point clouds: the feature points of a scan or a map, with one matching label each.

use crate::math::Iso3;
use semgraph::voxel::voxel_centroids;

/// Points with a matching label each (see [`crate::ClassPolicy`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LabelledCloud {
    /// Coordinates in metres.
    pub points: Vec<[f32; 3]>,
    /// One label per point.
    pub labels: Vec<u8>,
}

impl LabelledCloud {
    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether the cloud has no points.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Appends one point.
    pub fn push(&mut self, point: [f32; 3], label: u8) {
        self.points.push(point);
        self.labels.push(label);
    }

    /// Appends every point of `other`.
    pub fn extend(&mut self, other: &LabelledCloud) {
        self.points.extend_from_slice(&other.points);
        self.labels.extend_from_slice(&other.labels);
    }

    /// The cloud moved by `pose`.
    pub fn transformed(&self, pose: &Iso3) -> LabelledCloud {
        let pose = pose.cast::<f32>();
        LabelledCloud {
            points: self
                .points
                .iter()
                .map(|p| {
                    let q = pose * nalgebra::Point3::new(p[0], p[1], p[2]);
                    [q.x, q.y, q.z]
                })
                .collect(),
            labels: self.labels.clone(),
        }
    }

    /// One point per occupied (voxel, label) cell: the centroid of its points, in the order
    /// the cells were first met.
    pub fn voxel_downsampled(&self, voxel: f32) -> LabelledCloud {
        let tagged = self.points.iter().copied().zip(self.labels.iter().copied());
        let mut out = LabelledCloud::default();
        for (p, label) in voxel_centroids(tagged, voxel) {
            out.push(p, label);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn downsampling_averages_per_cell_and_label() {
        let mut cloud = LabelledCloud::default();
        cloud.push([0.1, 0.1, 0.1], 3);
        cloud.push([0.3, 0.3, 0.3], 3);
        cloud.push([0.2, 0.2, 0.2], 4); // same cell, other label
        cloud.push([1.5, 0.0, 0.0], 3);
        let down = cloud.voxel_downsampled(1.0);
        assert_eq!(down.labels, vec![3, 4, 3]);
        assert!((down.points[0][0] - 0.2).abs() < 1e-6);
        assert_eq!(down.points[1], [0.2; 3]);
        assert_eq!(down.points[2], [1.5, 0.0, 0.0]);
    }
}
