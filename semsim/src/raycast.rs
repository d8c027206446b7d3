//! Ray casting against the world: the primitives near the sensor indexed by azimuth sector,
//! and the analytic ground.

use crate::classes::class;
use crate::noise::{Dice, mix};
use crate::sectors::Sectors;
use crate::shapes::{Prepared, Primitive, Surface};
use crate::world::World;
use parry3d::bounding_volume::Aabb;
use parry3d::math::Vector;
use rustc_hash::FxHashMap as HashMap;

/// What a ray hit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Ray parameter (metres along a unit direction).
    pub t: f32,
    /// Raw SemanticKITTI class.
    pub semantic: u16,
    /// Instance id (0 for stuff and the ground).
    pub instance: u16,
    /// Diffuse reflectance of the surface hit.
    pub reflectance: f32,
    /// Cosine of the incidence angle, in `[0, 1]`.
    pub cos_incidence: f32,
}

/// The primitives near one sensor position, indexed for the rays of a sweep, with per-scan
/// instance ids.
pub struct Scene<'w> {
    world: &'w World,
    primitives: Vec<Primitive>,
    prepared: Vec<Prepared>,
    instances: Vec<u16>,
    sectors: Sectors,
    /// Mean free path in foliage (metres); `None`: foliage is solid.
    free_path: Option<f32>,
}

impl<'w> Scene<'w> {
    /// Gathers the world's primitives within `radius` metres of `center` at `time` seconds
    /// and indexes them by azimuth as seen from `center`. Things get instance ids 1, 2, ...
    /// in primitive order; primitives of one object share one.
    pub fn new(world: &'w World, center: [f32; 2], radius: f32, time: f32) -> Scene<'w> {
        let primitives = world.primitives_near(center, radius, time);
        let mut ids: HashMap<u64, u16> = HashMap::default();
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
        let sectors = Sectors::new(center, &aabbs);
        let prepared = primitives.iter().map(|p| p.shape.prepare()).collect();
        let porous = &world.config().porous_vegetation;
        Scene {
            world,
            primitives,
            prepared,
            instances,
            sectors,
            free_path: porous.enabled.then_some(porous.mean_free_path),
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

    /// Where the ray meets primitive `i`, if before `max_t`: its entry, or in porous foliage
    /// the depth where it meets a leaf (`None` when it passes through), and the entry
    /// normal. `ray_key` identifies the ray, so a leaf depth is the same whenever asked.
    fn meet(
        &self,
        i: usize,
        o: Vector,
        d: Vector,
        max_t: f32,
        ray_key: u64,
    ) -> Option<(f32, Vector)> {
        let p = &self.primitives[i];
        let span = self.prepared[i].intersect(o, d, max_t)?;
        match (p.surface, self.free_path) {
            (Surface::Foliage(_), Some(path)) => {
                let mut dice = Dice::new(ray_key ^ mix(p.object));
                let depth = -path * (1.0 - dice.unit()).ln();
                let t = span.t_in + depth;
                (t < span.t_out && t <= max_t).then_some((t, span.normal))
            }
            _ => Some((span.t_in, span.normal)),
        }
    }

    /// The first hit of the ray from `origin` along the unit direction `dir` (world frame)
    /// within `max_t`: a primitive or the ground, whichever is nearer. `ray_key` seeds the
    /// depth a ray reaches into foliage. Rays from within 2 m of the scene's centre are fast;
    /// others are tested against every primitive.
    pub fn cast(&self, origin: [f32; 3], dir: [f32; 3], max_t: f32, ray_key: u64) -> Option<Hit> {
        let (o, d) = (Vector::from(origin), Vector::from(dir));
        // The ground bounds the search: nothing beyond it can be seen. A metre more covers
        // the base cast's own error, when it converged.
        let start = self.world.ground_start(origin, dir, max_t);
        let ground_bound = match start {
            Some((t, true)) => (t + self.world.ground_margin(dir) + 1.0).min(max_t),
            _ => max_t,
        };
        let ground = start.map(|s| s.0);
        let nearest = self.sectors.cast(
            origin,
            dir,
            ground_bound,
            self.primitives.len(),
            |i, best| self.meet(i, o, d, best, ray_key).map(|m| m.0),
        );
        let object = nearest.and_then(|(i, t)| {
            let (_, normal) = self.meet(i, o, d, t, ray_key)?;
            let p = &self.primitives[i];
            let cos = if matches!(p.surface, Surface::Foliage(_)) && self.free_path.is_some() {
                // Leaves inside a crown face every way: |cos| is uniform on [0, 1] for a
                // spherical leaf-angle distribution.
                Dice::new(ray_key ^ mix(p.object ^ 0x1eaf)).unit()
            } else {
                (-normal.dot(d)).clamp(0.0, 1.0)
            };
            Some(Hit {
                t,
                semantic: p.semantic,
                instance: self.instances[i],
                reflectance: p.surface.reflectance(normal),
                cos_incidence: cos,
            })
        });
        let ground_max = object.map_or(max_t, |h| h.t);
        let ground = ground.and_then(|t0| self.world.ground_hit(origin, dir, t0, ground_max));
        match ground {
            Some((t, semantic)) if object.is_none_or(|h| t < h.t) => Some(Hit {
                t,
                semantic,
                instance: 0,
                reflectance: class::reflectance(semantic),
                cos_incidence: (-dir[2]).clamp(0.0, 1.0),
            }),
            _ => object,
        }
    }
}
