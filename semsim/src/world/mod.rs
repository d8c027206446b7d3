//! The procedural semantic world along a trajectory.
//!
//! Streets follow the trajectory's path: the road is the band around it, then the parking
//! strip, the sidewalk, a verge and the lots beyond ([`profile`]). Objects are placed from
//! hashed cells of world x/y, one layer per kind of object ([`layers`]), and snapped to the
//! street they face, so the world depends only on the trajectory's geometry and the seed: a
//! place is the same on every visit, from either direction. What changes with time is
//! explicit: parked cars come and go ([`parking`]), moving vehicles and people follow the
//! path ([`agents`]).

mod agents;
mod buildings;
mod furniture;
mod layers;
mod parking;
mod profile;
mod repetition;
mod terrain;
mod vegetation;
mod vehicles;

pub use parking::ParkedCars;
pub use repetition::Repetition;
pub use terrain::Terrain;
pub use vegetation::PorousVegetation;

use crate::classes::class;
use crate::ground::Ground;
use crate::road::Road;
use crate::shapes::{Primitive, Shape, Surface};
use agents::Agent;
use semgraph::math::Iso3;
use serde::{Deserialize, Serialize};

/// Beyond this distance (metres) from the path the world is "background".
const REACH: f32 = 45.0;

/// Options of the world: its seed, its traffic, and the switches and parameters of the
/// phenomena it models (each documented with the source of its values).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WorldConfig {
    /// Seed of everything random in the world.
    pub seed: u64,
    /// Moving vehicles per kilometre of path.
    pub moving_vehicles_per_km: f32,
    /// Moving people per kilometre of path.
    pub moving_people_per_km: f32,
    /// Parked cars: how many spots are taken, and how they change between visits.
    #[serde(default)]
    pub parked_cars: ParkedCars,
    /// Row houses and avenue trees repeated along streets.
    #[serde(default)]
    pub repetition: Repetition,
    /// Road camber, curbs and uneven verges.
    #[serde(default)]
    pub terrain: Terrain,
    /// Foliage that lets rays in.
    #[serde(default)]
    pub porous_vegetation: PorousVegetation,
}

impl Default for WorldConfig {
    /// Seed 0, 10 moving vehicles and 16 moving people per km, every phenomenon on.
    fn default() -> Self {
        WorldConfig {
            seed: 0,
            moving_vehicles_per_km: 10.0,
            moving_people_per_km: 16.0,
            parked_cars: ParkedCars::default(),
            repetition: Repetition::default(),
            terrain: Terrain::default(),
            porous_vegetation: PorousVegetation::default(),
        }
    }
}

impl WorldConfig {
    /// Checks that the values make sense.
    ///
    /// # Errors
    /// A message naming the first bad field.
    pub fn validate(&self) -> std::result::Result<(), String> {
        let p = &self.parked_cars;
        if !(0.0..=1.0).contains(&p.occupancy) {
            return Err(format!(
                "parked_cars.occupancy {} is not a probability",
                p.occupancy
            ));
        }
        let positive = [
            ("parked_cars.mean_stay_s", p.mean_stay_s),
            ("repetition.tree_spacing", self.repetition.tree_spacing),
            (
                "porous_vegetation.mean_free_path",
                self.porous_vegetation.mean_free_path,
            ),
            ("terrain.roughness_scale", self.terrain.roughness_scale),
        ];
        if let Some((name, v)) = positive.iter().find(|(_, v)| !(v.is_finite() && *v > 0.0)) {
            return Err(format!("{name} {v} must be positive"));
        }
        let non_negative = [
            ("moving_vehicles_per_km", self.moving_vehicles_per_km),
            ("moving_people_per_km", self.moving_people_per_km),
            ("terrain.camber", self.terrain.camber),
            ("terrain.curb_height", self.terrain.curb_height),
            ("terrain.roughness", self.terrain.roughness),
        ];
        if let Some((name, v)) = non_negative
            .iter()
            .find(|(_, v)| !(v.is_finite() && *v >= 0.0))
        {
            return Err(format!("{name} {v} must be at least 0"));
        }
        if self.repetition.designs == 0 {
            return Err("repetition.designs must be at least 1".into());
        }
        Ok(())
    }
}

/// The world around a trajectory.
#[derive(Clone, Debug)]
pub struct World {
    config: WorldConfig,
    road: Road,
    ground: Ground,
    /// The street profile's noise at each road sample, left side then right side.
    profile_noise: Vec<[profile::ProfileNoise; 2]>,
    agents: Vec<Agent>,
    /// Whether the object layers are placed (off only for the test scenes).
    layers: bool,
    /// Primitives added by hand (test scenes).
    extra: Vec<Primitive>,
}

impl World {
    /// Builds the world around the LiDAR poses of a trajectory (all of its frames, so that
    /// simulating a subset gives the same world), the sensor `mount_height` metres above
    /// the ground.
    pub fn new(lidar_poses: &[Iso3], mount_height: f32, config: WorldConfig) -> World {
        let samples: Vec<[f32; 3]> = lidar_poses
            .iter()
            .map(|p| {
                let t = p.translation.vector;
                [t.x as f32, t.y as f32, t.z as f32 - mount_height]
            })
            .collect();
        let road = Road::new(&samples, REACH);
        let ground = Ground::new(road.samples(), 160.0, |x, y| {
            road.nearest(x, y).map(|h| h.ground)
        });
        let profile_noise = profile::sample_noise(&road, config.seed);
        let agents = agents::agents(&road, &config);
        World {
            config,
            road,
            ground,
            profile_noise,
            agents,
            layers: true,
            extra: Vec::new(),
        }
    }

    /// The world's options.
    pub fn config(&self) -> &WorldConfig {
        &self.config
    }

    /// Every primitive within `radius` metres (in x/y) of `center` at time `time` seconds
    /// (from the start of the sequence): the static world, the parked cars there at that
    /// time, and the moving agents.
    pub fn primitives_near(&self, center: [f32; 2], radius: f32, time: f32) -> Vec<Primitive> {
        let mut out = self.extra.clone();
        if self.layers {
            for layer in layers::Layer::ALL {
                self.layer_near(layer, center, radius, time, &mut out);
            }
            self.agents_near(center, radius, time, &mut out);
        }
        let r2 = (radius + 15.0).powi(2);
        out.retain(|p| {
            let a = p.shape.aabb();
            let cx = center[0].clamp(a.mins.x, a.maxs.x);
            let cy = center[1].clamp(a.mins.y, a.maxs.y);
            (cx - center[0]).powi(2) + (cy - center[1]).powi(2) <= r2
        });
        out
    }

    /// A world with the ground of the trajectory and only `primitives` on it: no streets'
    /// objects and no traffic (test scenes).
    #[cfg(test)]
    pub(crate) fn bare(
        lidar_poses: &[Iso3],
        mount_height: f32,
        config: WorldConfig,
        primitives: Vec<Primitive>,
    ) -> World {
        World {
            layers: false,
            extra: primitives,
            ..World::new(lidar_poses, mount_height, config)
        }
    }
}

/// The surface of a class: foliage for vegetation, matte otherwise, with the class's
/// reflectance.
fn surface_of(semantic: u16) -> Surface {
    let r = class::reflectance(semantic);
    if semantic == class::VEGETATION {
        Surface::Foliage(r)
    } else {
        Surface::Matte(r)
    }
}

/// Appends a primitive of `semantic` with its class's surface.
fn push(out: &mut Vec<Primitive>, shape: Shape, semantic: u16, object: u64) {
    out.push(Primitive {
        shape,
        semantic,
        object,
        surface: surface_of(semantic),
    });
}

#[cfg(test)]
mod tests;
