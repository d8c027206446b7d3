//! Ray casting against the world: a parry3d BVH over the primitives near the sensor, and
//! the analytic ground.

use crate::shapes::{Primitive, class};
use crate::world::World;
use parry3d::bounding_volume::Aabb;
use parry3d::math::Vector;
use parry3d::partitioning::{Bvh, BvhBuildStrategy};
use parry3d::query::Ray;
use std::collections::HashMap;

/// What a ray hit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Ray parameter (metres along a unit direction).
    pub t: f32,
    /// Raw SemanticKITTI class.
    pub semantic: u16,
    /// Instance id (0 for stuff and the ground).
    pub instance: u16,
}

/// The primitives near one sensor position in a BVH, with per-scan instance ids.
pub struct Scene<'w> {
    world: &'w World,
    primitives: Vec<Primitive>,
    instances: Vec<u16>,
    bvh: Bvh,
}

impl<'w> Scene<'w> {
    /// Gathers the world's primitives within `radius` metres of `center` at `time` seconds
    /// and builds their BVH (PLOC). Things get instance ids 1, 2, ... in primitive order;
    /// primitives of one object share one.
    pub fn new(world: &'w World, center: [f32; 2], radius: f32, time: f32) -> Scene<'w> {
        let primitives = world.primitives_near(center, radius, time);
        let mut ids: HashMap<u64, u16> = HashMap::new();
        let instances = primitives
            .iter()
            .map(|p| {
                if !class::is_thing(p.semantic) {
                    return 0;
                }
                let next = (ids.len() + 1).min(usize::from(u16::MAX)) as u16;
                *ids.entry(p.object).or_insert(next)
            })
            .collect();
        let aabbs: Vec<Aabb> = primitives.iter().map(|p| p.shape.aabb()).collect();
        let bvh = Bvh::from_leaves(BvhBuildStrategy::Ploc, &aabbs);
        Scene {
            world,
            primitives,
            instances,
            bvh,
        }
    }

    /// Number of primitives in the scene.
    pub fn len(&self) -> usize {
        self.primitives.len()
    }

    /// Whether the scene holds no primitive.
    pub fn is_empty(&self) -> bool {
        self.primitives.is_empty()
    }

    /// The primitives of the scene.
    pub fn primitives(&self) -> &[Primitive] {
        &self.primitives
    }

    /// The first hit of the ray from `origin` along the unit direction `dir` (world frame)
    /// within `max_t`: a primitive or the ground, whichever is nearer.
    pub fn cast(&self, origin: [f32; 3], dir: [f32; 3], max_t: f32) -> Option<Hit> {
        let ray = Ray::new(Vector::from(origin), Vector::from(dir));
        let object = self
            .bvh
            .cast_ray(&ray, max_t, |i, best| {
                self.primitives[i as usize].shape.cast(&ray, best)
            })
            .map(|(i, t)| Hit {
                t,
                semantic: self.primitives[i as usize].semantic,
                instance: self.instances[i as usize],
            });
        let ground_max = object.map_or(max_t, |h| h.t);
        match self.world.cast_ground(origin, dir, ground_max) {
            Some(t) if object.is_none_or(|h| t < h.t) => {
                let x = origin[0] + t * dir[0];
                let y = origin[1] + t * dir[1];
                Some(Hit {
                    t,
                    semantic: self.world.ground_class(x, y),
                    instance: 0,
                })
            }
            _ => object,
        }
    }
}
