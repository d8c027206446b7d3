//! The local map of scan-to-map odometry: edge and surface points in the world frame, kept
//! on voxel grids (a few points per voxel and label) and cropped around the sensor.

use crate::cloud::LabelledCloud;
use crate::features::Features;
use crate::registration::Target;
use rustc_hash::FxHashMap;
use semgraph::voxel::voxel_key;
use serde::{Deserialize, Serialize};

/// Settings of the local map.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LocalMapConfig {
    /// Voxel of the edge map (m).
    pub edge_voxel: f32,
    /// Voxel of the surface map (m).
    pub surface_voxel: f32,
    /// Points kept per voxel and label; later points of a full voxel are ignored.
    pub points_per_voxel: usize,
    /// Voxels farther than this from the sensor (m) are dropped.
    pub max_distance: f32,
}

impl Default for LocalMapConfig {
    /// F-LOAM's grids (0.4 m edges, 0.8 m surfaces) and 100 m crop; 4 points a voxel.
    fn default() -> Self {
        LocalMapConfig {
            edge_voxel: 0.4,
            surface_voxel: 0.8,
            points_per_voxel: 4,
            max_distance: 100.0,
        }
    }
}

/// Points on a voxel grid, a few per (voxel, label).
#[derive(Clone, Debug, Default)]
struct VoxelGrid {
    voxel: f32,
    cells: FxHashMap<([i32; 3], u8), Vec<[f32; 3]>>,
}

impl VoxelGrid {
    fn insert(&mut self, cloud: &LabelledCloud, cap: usize) {
        for (p, &label) in cloud.points.iter().zip(&cloud.labels) {
            let cell = self
                .cells
                .entry((voxel_key(p, self.voxel), label))
                .or_default();
            if cell.len() < cap {
                cell.push(*p);
            }
        }
    }

    fn crop(&mut self, center: [f32; 3], max_distance: f32) {
        let max_cells = (max_distance / self.voxel).ceil() as i32 + 1;
        let c = voxel_key(&center, self.voxel);
        self.cells.retain(|(key, _), _| {
            let d2: i64 = (0..3)
                .map(|k| (i64::from(key[k]) - i64::from(c[k])).pow(2))
                .sum();
            d2 <= i64::from(max_cells).pow(2)
        });
    }

    fn cloud(&self) -> LabelledCloud {
        let mut out = LabelledCloud::default();
        for ((_, label), points) in &self.cells {
            for p in points {
                out.push(*p, *label);
            }
        }
        out
    }

    fn len(&self) -> usize {
        self.cells.values().map(Vec::len).sum()
    }
}

/// Edge and surface maps in the world frame.
#[derive(Clone, Debug)]
pub struct LocalMap {
    config: LocalMapConfig,
    edges: VoxelGrid,
    surfaces: VoxelGrid,
}

impl LocalMap {
    /// An empty map.
    pub fn new(config: LocalMapConfig) -> LocalMap {
        let grid = |voxel| VoxelGrid {
            voxel,
            ..VoxelGrid::default()
        };
        LocalMap {
            config,
            edges: grid(config.edge_voxel),
            surfaces: grid(config.surface_voxel),
        }
    }

    /// Adds world-frame features, then drops what is farther than the crop distance from
    /// `sensor`.
    pub fn update(&mut self, world: &Features, sensor: [f32; 3]) {
        let cap = self.config.points_per_voxel.max(1);
        self.edges.insert(&world.edges, cap);
        self.surfaces.insert(&world.surfaces, cap);
        self.edges.crop(sensor, self.config.max_distance);
        self.surfaces.crop(sensor, self.config.max_distance);
    }

    /// The map's points as a registration target.
    pub fn target(&self) -> Target {
        Target::new(&Features {
            edges: self.edges.cloud(),
            surfaces: self.surfaces.cloud(),
        })
    }

    /// Points in the edge and surface maps.
    pub fn len(&self) -> (usize, usize) {
        (self.edges.len(), self.surfaces.len())
    }

    /// Whether both maps are empty.
    pub fn is_empty(&self) -> bool {
        self.edges.cells.is_empty() && self.surfaces.cells.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn voxels_are_capped_and_far_voxels_cropped() {
        let mut map = LocalMap::new(LocalMapConfig {
            points_per_voxel: 2,
            max_distance: 10.0,
            ..LocalMapConfig::default()
        });
        let mut surfaces = LabelledCloud::default();
        for i in 0..5 {
            surfaces.push([0.1 + 0.01 * i as f32, 0.1, 0.1], 7);
        }
        surfaces.push([0.1, 0.1, 0.1], 8); // another label, same voxel
        surfaces.push([50.0, 0.0, 0.0], 7); // beyond the crop
        map.update(
            &Features {
                edges: LabelledCloud::default(),
                surfaces,
            },
            [0.0; 3],
        );
        assert_eq!(map.len(), (0, 3));
    }
}
