//! The local map of scan-to-map odometry: edge and surface points in the world frame, kept
//! on voxel grids (a few points per voxel and label) and cropped around the sensor.

use crate::cloud::LabelledCloud;
use crate::features::Features;
use crate::registration::Target;
use rustc_hash::FxHashMap;
use semgraph::voxel::voxel_key;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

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
    /// The registration target (the map's kd-trees) is rebuilt once the points added since
    /// the last build exceed this fraction of the map; until then the newest points are
    /// not matched against. 0 rebuilds after every update.
    pub rebuild_fraction: f32,
}

impl Default for LocalMapConfig {
    /// F-LOAM's grids (0.4 m edges, 0.8 m surfaces) and 100 m crop; 4 points a voxel; the
    /// target rebuilt when 1% of the map is new (a full voxel takes no more points, so a
    /// frame adds only what it sees for the first time; on simulated 00, frames 0..400,
    /// rebuilding after every scan cost 25% more time for an ATE of 0.058 m instead of
    /// 0.061 m, 5% staleness gave 0.075 m).
    fn default() -> Self {
        LocalMapConfig {
            edge_voxel: 0.4,
            surface_voxel: 0.8,
            points_per_voxel: 4,
            max_distance: 100.0,
            rebuild_fraction: 0.01,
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
    /// Inserts the points of `cloud` into cells with room; returns how many went in.
    fn insert(&mut self, cloud: &LabelledCloud, cap: usize) -> usize {
        let mut added = 0;
        for (p, &label) in cloud.points.iter().zip(&cloud.labels) {
            let cell = self
                .cells
                .entry((voxel_key(p, self.voxel), label))
                .or_default();
            if cell.len() < cap {
                cell.push(*p);
                added += 1;
            }
        }
        added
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

/// Edge and surface maps in the world frame, and the registration target built from them.
#[derive(Clone)]
pub struct LocalMap {
    config: LocalMapConfig,
    edges: VoxelGrid,
    surfaces: VoxelGrid,
    /// The last target built, shared by clones.
    target: Option<Arc<Target>>,
    /// Points added since `target` was built.
    added_since_build: usize,
}

impl std::fmt::Debug for LocalMap {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LocalMap")
            .field("config", &self.config)
            .field("len", &self.len())
            .field("added_since_build", &self.added_since_build)
            .finish()
    }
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
            target: None,
            added_since_build: 0,
        }
    }

    /// Adds world-frame features, then drops what is farther than the crop distance from
    /// `sensor`.
    pub fn update(&mut self, world: &Features, sensor: [f32; 3]) {
        let cap = self.config.points_per_voxel.max(1);
        self.added_since_build += self.edges.insert(&world.edges, cap);
        self.added_since_build += self.surfaces.insert(&world.surfaces, cap);
        self.edges.crop(sensor, self.config.max_distance);
        self.surfaces.crop(sensor, self.config.max_distance);
    }

    /// The map's points as a registration target: the last one built while fewer than
    /// [`LocalMapConfig::rebuild_fraction`] of the points are new, else a new one.
    pub fn target(&mut self) -> Arc<Target> {
        let (edges, surfaces) = self.len();
        let stale = self.added_since_build as f32
            > self.config.rebuild_fraction * (edges + surfaces) as f32;
        match &self.target {
            Some(target) if !stale => Arc::clone(target),
            _ => {
                let target = Arc::new(Target::new(&Features {
                    edges: self.edges.cloud(),
                    surfaces: self.surfaces.cloud(),
                }));
                self.target = Some(Arc::clone(&target));
                self.added_since_build = 0;
                target
            }
        }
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

    /// A cloud of `n` surface points on a line along x from `x0`, 1 m apart.
    fn surfaces(x0: f32, n: usize) -> Features {
        let mut surfaces = LabelledCloud::default();
        for i in 0..n {
            surfaces.push([x0 + i as f32, 0.5, 0.5], 7);
        }
        Features {
            edges: LabelledCloud::default(),
            surfaces,
        }
    }

    #[test]
    fn the_target_is_rebuilt_once_enough_of_the_map_is_new() {
        let mut map = LocalMap::new(LocalMapConfig {
            rebuild_fraction: 0.1,
            ..LocalMapConfig::default()
        });
        map.update(&surfaces(0.0, 50), [0.0; 3]);
        assert_eq!(map.target().surfaces.len(), 50);
        // 5 new points of 55: under 10%, the old target stands.
        map.update(&surfaces(50.0, 5), [0.0; 3]);
        assert_eq!(map.target().surfaces.len(), 50);
        // 5 more (10 of 60 new): rebuilt with all of them.
        map.update(&surfaces(55.0, 5), [0.0; 3]);
        assert_eq!(map.target().surfaces.len(), 60);
        // Points into full voxels add nothing.
        map.update(&surfaces(0.0, 50), [0.0; 3]);
        map.update(&surfaces(0.0, 50), [0.0; 3]);
        map.update(&surfaces(0.0, 50), [0.0; 3]);
        map.update(&surfaces(0.0, 50), [0.0; 3]);
        assert_eq!(map.len(), (0, 60 * 4 - 10 * 3));
    }
}
