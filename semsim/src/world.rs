//! The procedural semantic world along a trajectory.
//!
//! Streets follow the trajectory's path: the road is the band around it, then the parking
//! strip, the sidewalk, a verge and the lots beyond. Objects are placed from hashed cells of
//! world x/y (one layer per kind of object) and snapped to the street they face, so the world
//! depends only on the trajectory's geometry and the seed: a place is the same on every visit,
//! from either direction. Moving vehicles and people follow the path as a function of time.

use crate::ground::Ground;
use crate::noise::{Dice, cell_hash, value_noise};
use crate::road::{Road, RoadHit};
use crate::shapes::{Primitive, Shape, class};
use parry3d::math::Vector;
use semgraph::math::Iso3;
use std::collections::HashMap;

/// Beyond this distance (metres) from the path the world is "background".
const REACH: f32 = 45.0;

/// Options of the world.
#[derive(Clone, Debug, PartialEq)]
pub struct WorldConfig {
    /// Seed of everything random in the world.
    pub seed: u64,
    /// Moving vehicles per kilometre of path.
    pub moving_vehicles_per_km: f32,
    /// Moving people per kilometre of path.
    pub moving_people_per_km: f32,
}

impl Default for WorldConfig {
    fn default() -> Self {
        WorldConfig {
            seed: 0,
            moving_vehicles_per_km: 10.0,
            moving_people_per_km: 16.0,
        }
    }
}

/// The street cross-section at a place.
#[derive(Clone, Copy, Debug)]
struct Profile {
    /// Half width of the carriageway (metres from the path).
    road_half: f32,
    /// Whether the side has a parking strip inside the road edge.
    parking: bool,
    /// Sidewalk width (0: none).
    sidewalk: f32,
    /// Verge width between the sidewalk and the property line.
    verge: f32,
    /// Ground class of the verge.
    verge_class: u16,
    /// 0 (fields, parks) to 1 (dense houses).
    urban: f32,
    /// Property line: 0 nothing, 1 fence, 2 hedge.
    boundary: u8,
}

impl Profile {
    /// Distance from the path to the outer sidewalk edge.
    fn curb_out(&self) -> f32 {
        self.road_half + self.sidewalk
    }

    /// Distance from the path to the property line.
    fn property(&self) -> f32 {
        self.road_half + self.sidewalk + self.verge
    }
}

/// A moving vehicle or person following the path.
#[derive(Clone, Copy, Debug)]
struct Agent {
    id: u64,
    start: f32,
    speed: f32,
    lateral: f32,
    semantic: u16,
    size: [f32; 3],
    sidewalk: bool,
}

/// One placed object: where it stands and the dice that shapes it.
#[derive(Clone, Debug)]
struct Placement {
    at: [f32; 2],
    radius: f32,
    priority: u64,
    yaw: f32,
    /// Footprint (length along the street, depth) for buildings.
    footprint: [f32; 2],
    hit: Option<RoadHit>,
    profile: Profile,
    dice: Dice,
}

/// Layers of objects, each on its own grid of cells.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Layer {
    Parked,
    Tree,
    Bush,
    Boundary,
    Pole,
    Sign,
    Building,
    Background,
}

impl Layer {
    const ALL: [Layer; 8] = [
        Layer::Parked,
        Layer::Tree,
        Layer::Bush,
        Layer::Boundary,
        Layer::Pole,
        Layer::Sign,
        Layer::Building,
        Layer::Background,
    ];

    /// Cell side (metres).
    fn cell(self) -> f32 {
        match self {
            Layer::Parked => 6.0,
            Layer::Tree => 8.0,
            Layer::Bush => 6.0,
            Layer::Boundary => 8.0,
            Layer::Pole => 12.0,
            Layer::Sign => 14.0,
            Layer::Building => 16.0,
            Layer::Background => 22.0,
        }
    }

    /// Largest object radius, for the conflict search.
    fn max_radius(self) -> f32 {
        match self {
            Layer::Parked => 6.5,
            Layer::Tree => 4.5,
            Layer::Bush => 0.0,
            Layer::Boundary => 0.0,
            Layer::Pole => 11.0,
            Layer::Sign => 8.0,
            Layer::Building => 20.0,
            Layer::Background => 10.0,
        }
    }

    /// Whether overlaps are resolved in full priority order ([`World::wins`]: dense
    /// packing, long building frontage) rather than by the one-step rule
    /// ([`World::loses_conflict`]: sparser, for street furniture and trees).
    fn packed(self) -> bool {
        self == Layer::Building
    }

    fn tag(self) -> u64 {
        self as u64 + 1
    }
}

/// The world around a trajectory.
#[derive(Clone, Debug)]
pub struct World {
    config: WorldConfig,
    road: Road,
    ground: Ground,
    agents: Vec<Agent>,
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
        let ground = Ground::new(road.samples(), 160.0);
        let km = road.length() / 1000.0;
        let mut agents = Vec::new();
        let mut dice = Dice::new(config.seed ^ 0xa9e7);
        let n_vehicles = (km * config.moving_vehicles_per_km).round() as usize;
        let n_people = (km * config.moving_people_per_km).round() as usize;
        for k in 0..n_vehicles + n_people {
            let vehicle = k < n_vehicles;
            let forward = dice.chance(0.5);
            let (semantic, size) = if !vehicle {
                (class::MOVING_PERSON, [0.6, 0.5, dice.range(1.55, 1.9)])
            } else {
                let r = dice.unit();
                if r < 0.82 {
                    let l = dice.range(3.9, 4.8);
                    (
                        class::MOVING_CAR,
                        [l, dice.range(1.7, 1.9), dice.range(1.4, 1.6)],
                    )
                } else if r < 0.93 {
                    let l = dice.range(7.0, 11.0);
                    (class::MOVING_TRUCK, [l, 2.5, dice.range(3.0, 3.6)])
                } else {
                    let l = dice.range(5.0, 7.0);
                    (class::MOVING_OTHER_VEHICLE, [l, 2.1, dice.range(2.3, 2.9)])
                }
            };
            let speed = if vehicle {
                dice.range(6.0, 13.0)
            } else {
                dice.range(0.9, 1.7)
            };
            let lateral = match (vehicle, forward) {
                (true, true) => 0.0,
                (true, false) => 3.3,
                (false, _) => {
                    if dice.chance(0.5) {
                        1.0
                    } else {
                        -1.0
                    }
                }
            };
            agents.push(Agent {
                id: 1_000_000 + k as u64,
                start: dice.range(0.0, road.length().max(1.0)),
                speed: if forward { speed } else { -speed },
                lateral,
                semantic,
                size,
                sidewalk: !vehicle,
            });
        }
        World {
            config,
            road,
            ground,
            agents,
        }
    }

    /// The world's options.
    pub fn config(&self) -> &WorldConfig {
        &self.config
    }

    /// Ground height at world `(x, y)`.
    pub fn ground_height(&self, x: f32, y: f32) -> f32 {
        self.ground.height(x, y)
    }

    /// First hit of the ray `o + t d` (unit `d`) with the ground within `max_t`.
    pub(crate) fn cast_ground(&self, o: [f32; 3], d: [f32; 3], max_t: f32) -> Option<f32> {
        self.ground.cast(o, d, max_t)
    }

    /// The raw SemanticKITTI class of the ground at world `(x, y)`.
    pub fn ground_class(&self, x: f32, y: f32) -> u16 {
        let Some(hit) = self.road.nearest(x, y) else {
            return class::TERRAIN;
        };
        let p = self.profile(&hit);
        let d = hit.dist;
        if d < p.road_half {
            if p.parking && d > p.road_half - 2.3 {
                class::PARKING
            } else if d > p.road_half - 0.4 && d < p.road_half - 0.25 {
                class::LANE_MARKING
            } else {
                class::ROAD
            }
        } else if d < p.curb_out() {
            class::SIDEWALK
        } else if d < p.property() {
            p.verge_class
        } else if p.urban > 0.75 && value_noise(self.config.seed, 41, x, y, 25.0) > 0.6 {
            class::OTHER_GROUND
        } else {
            class::TERRAIN
        }
    }

    /// The street profile at a road hit: shared fields from the closest path point,
    /// per-side fields from a point 15 m out on the hit's side.
    fn profile(&self, hit: &RoadHit) -> Profile {
        let seed = self.config.seed;
        let [cx, cy] = hit.closest;
        let n = [-hit.tangent[1] * hit.side, hit.tangent[0] * hit.side];
        let (sx, sy) = (cx + 15.0 * n[0], cy + 15.0 * n[1]);
        let f = |layer: u64, x: f32, y: f32, scale: f32| value_noise(seed, layer, x, y, scale);
        let road_half = 3.6 + 1.8 * f(1, cx, cy, 90.0);
        let sidewalk_n = f(2, sx, sy, 70.0);
        let sidewalk = if sidewalk_n < 0.22 {
            0.0
        } else {
            1.6 + 2.2 * sidewalk_n
        };
        let urban = f(3, sx, sy, 110.0);
        let verge = 0.8 + 6.0 * f(4, sx, sy, 60.0) * (1.2 - urban);
        let v = f(5, sx, sy, 50.0);
        let verge_class = if v > 0.85 {
            class::OTHER_GROUND
        } else {
            class::TERRAIN
        };
        let b = f(6, sx, sy, 55.0);
        let boundary = if b < 0.3 {
            0
        } else if b < 0.55 {
            1
        } else {
            2
        };
        Profile {
            road_half,
            parking: f(7, sx, sy, 80.0) > 0.58,
            sidewalk,
            verge,
            verge_class,
            urban,
            boundary,
        }
    }

    /// Every primitive within `radius` metres (in x/y) of `center` at time `time` seconds:
    /// the static world plus the moving agents.
    pub fn primitives_near(&self, center: [f32; 2], radius: f32, time: f32) -> Vec<Primitive> {
        let mut out = Vec::new();
        for layer in Layer::ALL {
            self.layer_near(layer, center, radius + layer.max_radius() + 10.0, &mut out);
        }
        self.agents_near(center, radius, time, &mut out);
        let r2 = (radius + 15.0).powi(2);
        out.retain(|p| {
            let a = p.shape.aabb();
            let cx = center[0].clamp(a.mins.x, a.maxs.x);
            let cy = center[1].clamp(a.mins.y, a.maxs.y);
            (cx - center[0]).powi(2) + (cy - center[1]).powi(2) <= r2
        });
        out
    }

    /// The placement of a layer's object in cell `(ix, iy)`, before conflicts.
    fn place(&self, layer: Layer, ix: i64, iy: i64) -> Option<Placement> {
        let cell = layer.cell();
        let mut dice = Dice::for_cell(self.config.seed, layer.tag(), ix, iy);
        let priority = dice.next_u64();
        let (x, y) = (
            (ix as f32 + dice.unit()) * cell,
            (iy as f32 + dice.unit()) * cell,
        );
        let hit = self.road.nearest(x, y);
        if layer == Layer::Background {
            if hit.is_some() || !dice.chance(0.55) {
                return None;
            }
            let profile = self.profile_at_background(x, y);
            return Some(Placement {
                at: [x, y],
                radius: dice.range(5.0, 10.0),
                priority,
                yaw: dice.range(0.0, std::f32::consts::PI),
                footprint: [0.0; 2],
                hit: None,
                profile,
                dice,
            });
        }
        let hit = hit?;
        let profile = self.profile(&hit);
        let tangent_yaw = hit.tangent[1].atan2(hit.tangent[0]);
        let snap = |lateral: f32| -> [f32; 2] {
            let n = [-hit.tangent[1] * hit.side, hit.tangent[0] * hit.side];
            [
                hit.closest[0] + lateral * n[0],
                hit.closest[1] + lateral * n[1],
            ]
        };
        let mut footprint = [0.0; 2];
        let (at, radius, yaw) = match layer {
            Layer::Parked => {
                if !profile.parking || hit.dist > profile.curb_out() + 3.0 || !dice.chance(0.65) {
                    return None;
                }
                // No parking within 16 m of a crossing or joining street.
                let at = snap(profile.road_half - 1.15);
                if self.road.crossing_within(at[0], at[1], hit.tangent, 16.0) {
                    return None;
                }
                (at, 3.0, tangent_yaw)
            }
            Layer::Tree => {
                let in_verge = profile.verge > 2.2
                    && hit.dist > profile.curb_out()
                    && hit.dist < profile.property() + 2.0;
                if in_verge && dice.chance(0.35) {
                    (
                        snap(profile.curb_out() + profile.verge * 0.5),
                        dice.range(2.5, 4.0),
                        0.0,
                    )
                } else if hit.dist > profile.property() + 1.5
                    && dice.chance(0.15 - 0.1 * profile.urban)
                {
                    ([x, y], dice.range(2.5, 4.5), 0.0)
                } else {
                    return None;
                }
            }
            Layer::Bush => {
                if hit.dist < profile.curb_out() + 0.6
                    || !dice.chance(0.12 + 0.1 * (1.0 - profile.urban))
                {
                    return None;
                }
                ([x, y], 0.0, 0.0)
            }
            Layer::Boundary => {
                if profile.boundary == 0 || hit.dist > profile.property() + 12.0 {
                    return None;
                }
                (snap(profile.property() + 0.3), 0.0, tangent_yaw)
            }
            Layer::Pole => {
                if hit.dist > profile.curb_out() + 6.0 || !dice.chance(0.85) {
                    return None;
                }
                (snap(profile.road_half + 0.5), 10.0, tangent_yaw)
            }
            Layer::Sign => {
                if hit.dist > profile.curb_out() + 6.0 || !dice.chance(0.55) {
                    return None;
                }
                (snap(profile.road_half + 0.9), 7.0, tangent_yaw)
            }
            Layer::Building => {
                if !dice.chance(0.45 + 0.55 * profile.urban) {
                    return None;
                }
                let len = dice.range(14.0, 34.0);
                let depth = dice.range(8.0, 15.0);
                let setback = dice.range(0.3, 1.0 + 2.0 * (1.0 - profile.urban));
                let centre = profile.property() + setback + depth * 0.5;
                footprint = [len, depth];
                (snap(centre), 0.5 * len.max(depth) + 1.5, tangent_yaw)
            }
            Layer::Background => return None,
        };
        // The snapped place must not stand on any street's carriageway (or sidewalk).
        let clearance = match layer {
            Layer::Parked => Some(-2.4),
            Layer::Pole | Layer::Sign => Some(0.3),
            _ => None,
        };
        let clear = match clearance {
            Some(m) => self.clear_of_streets(at[0], at[1], m, false),
            None => self.clear_of_streets(at[0], at[1], 0.3, true),
        };
        if !clear {
            return None;
        }
        Some(Placement {
            at,
            radius,
            priority,
            yaw,
            footprint,
            hit: Some(hit),
            profile,
            dice,
        })
    }

    /// Whether `(x, y)` is at least `margin` metres beyond the carriageway (with
    /// `past_sidewalk`: beyond the sidewalk) of the nearest street.
    fn clear_of_streets(&self, x: f32, y: f32, margin: f32, past_sidewalk: bool) -> bool {
        self.road.nearest(x, y).is_none_or(|h| {
            let p = self.profile(&h);
            let edge = if past_sidewalk {
                p.curb_out()
            } else {
                p.road_half
            };
            h.dist >= edge + margin
        })
    }

    /// A profile for the background (beyond the streets).
    fn profile_at_background(&self, x: f32, y: f32) -> Profile {
        Profile {
            road_half: 0.0,
            parking: false,
            sidewalk: 0.0,
            verge: 0.0,
            verge_class: class::TERRAIN,
            urban: value_noise(self.config.seed, 3, x, y, 110.0),
            boundary: 0,
        }
    }

    /// Appends the objects of one layer within `radius` of `center`.
    fn layer_near(&self, layer: Layer, center: [f32; 2], radius: f32, out: &mut Vec<Primitive>) {
        let cell = layer.cell();
        let lo = (
            ((center[0] - radius) / cell).floor() as i64,
            ((center[1] - radius) / cell).floor() as i64,
        );
        let hi = (
            ((center[0] + radius) / cell).floor() as i64,
            ((center[1] + radius) / cell).floor() as i64,
        );
        let rings = (2.0 * layer.max_radius() / cell).ceil() as i64;
        let mut cache: HashMap<(i64, i64), Option<Placement>> = HashMap::new();
        let mut won: HashMap<(i64, i64), bool> = HashMap::new();
        for ix in lo.0..=hi.0 {
            for iy in lo.1..=hi.1 {
                let Some(p) = cache
                    .entry((ix, iy))
                    .or_insert_with(|| self.place(layer, ix, iy))
                    .clone()
                else {
                    continue;
                };
                let lost = p.radius > 0.0
                    && if layer.packed() {
                        !self.wins(layer, ix, iy, rings, &mut cache, &mut won)
                    } else {
                        self.loses_conflict(layer, &p, ix, iy, rings, &mut cache)
                    };
                if lost {
                    continue;
                }
                let object = cell_hash(self.config.seed, layer.tag() << 32, ix, iy);
                self.build(layer, p, object, out);
            }
        }
    }

    /// Whether the placement of cell `(ix, iy)` stands: it exists and no placement of
    /// higher priority that stands overlaps it. This is the outcome of placing objects one
    /// by one in order of priority, skipping those that overlap one already placed, but
    /// computed locally (only chains of rising priority are followed), so every part of
    /// the world gets the same answer whichever region is asked for.
    fn wins(
        &self,
        layer: Layer,
        ix: i64,
        iy: i64,
        rings: i64,
        cache: &mut HashMap<(i64, i64), Option<Placement>>,
        won: &mut HashMap<(i64, i64), bool>,
    ) -> bool {
        if let Some(&w) = won.get(&(ix, iy)) {
            return w;
        }
        let Some(p) = cache
            .entry((ix, iy))
            .or_insert_with(|| self.place(layer, ix, iy))
            .clone()
        else {
            won.insert((ix, iy), false);
            return false;
        };
        let mut rivals = self.rivals(layer, &p, ix, iy, rings, cache);
        rivals.sort_unstable_by(|a, b| b.cmp(a));
        let w = !rivals
            .iter()
            .any(|&(_, jx, jy)| self.wins(layer, jx, jy, rings, cache, won));
        won.insert((ix, iy), w);
        w
    }

    /// Whether a neighbouring placement of higher priority overlaps `p`.
    fn loses_conflict(
        &self,
        layer: Layer,
        p: &Placement,
        ix: i64,
        iy: i64,
        rings: i64,
        cache: &mut HashMap<(i64, i64), Option<Placement>>,
    ) -> bool {
        !self.rivals(layer, p, ix, iy, rings, cache).is_empty()
    }

    /// The neighbouring placements (priority, cell) within `rings` cells of `(ix, iy)` that
    /// have a higher priority than `p` and overlap it.
    fn rivals(
        &self,
        layer: Layer,
        p: &Placement,
        ix: i64,
        iy: i64,
        rings: i64,
        cache: &mut HashMap<(i64, i64), Option<Placement>>,
    ) -> Vec<(u64, i64, i64)> {
        let mut rivals = Vec::new();
        for jx in ix - rings..=ix + rings {
            for jy in iy - rings..=iy + rings {
                if (jx, jy) == (ix, iy) {
                    continue;
                }
                let q = cache
                    .entry((jx, jy))
                    .or_insert_with(|| self.place(layer, jx, jy));
                if let Some(q) = q {
                    let d = (q.at[0] - p.at[0]).hypot(q.at[1] - p.at[1]);
                    if q.priority > p.priority && d < p.radius + q.radius {
                        rivals.push((q.priority, jx, jy));
                    }
                }
            }
        }
        rivals
    }

    /// Turns a placement into primitives.
    fn build(&self, layer: Layer, p: Placement, object: u64, out: &mut Vec<Primitive>) {
        let mut dice = p.dice;
        let [x, y] = p.at;
        let z = self.ground.height(x, y);
        let push = |out: &mut Vec<Primitive>, shape: Shape, semantic: u16, sub: u64| {
            out.push(Primitive {
                shape,
                semantic,
                object: object.wrapping_add(sub),
            });
        };
        let (s, c) = p.yaw.sin_cos();
        let along = |d: f32| [x + d * c, y + d * s];
        match layer {
            Layer::Parked => {
                let r = dice.unit();
                let flip = if dice.chance(0.5) {
                    std::f32::consts::PI
                } else {
                    0.0
                };
                let (semantic, l, w, h) = if r < 0.94 {
                    (
                        class::CAR,
                        dice.range(3.9, 4.8),
                        dice.range(1.7, 1.9),
                        dice.range(1.35, 1.6),
                    )
                } else if r < 0.97 {
                    (
                        class::TRUCK,
                        dice.range(6.5, 9.0),
                        2.45,
                        dice.range(2.9, 3.5),
                    )
                } else {
                    (
                        class::OTHER_VEHICLE,
                        dice.range(5.0, 6.5),
                        2.1,
                        dice.range(2.2, 2.8),
                    )
                };
                vehicle(out, [x, y, z], p.yaw + flip, [l, w, h], semantic, object);
            }
            Layer::Tree => {
                let trunk_r = dice.range(0.14, 0.32);
                let trunk_h = dice.range(2.0, 4.0);
                let crown = Vector::new(
                    dice.range(1.6, 3.4),
                    dice.range(1.6, 3.4),
                    dice.range(1.5, 3.2),
                );
                push(
                    out,
                    Shape::Cylinder {
                        base: Vector::new(x, y, z - 0.2),
                        radius: trunk_r,
                        height: trunk_h + crown.z * 0.5 + 0.2,
                    },
                    class::TRUNK,
                    0,
                );
                push(
                    out,
                    Shape::Ellipsoid {
                        center: Vector::new(x, y, z + trunk_h + crown.z * 0.8),
                        radii: crown,
                    },
                    class::VEGETATION,
                    1,
                );
            }
            Layer::Bush => {
                let radii = Vector::new(
                    dice.range(0.8, 2.4),
                    dice.range(0.8, 2.4),
                    dice.range(0.5, 1.4),
                );
                if !self.clear_of_streets(x, y, radii.x.max(radii.y), true) {
                    return;
                }
                push(
                    out,
                    Shape::Ellipsoid {
                        center: Vector::new(x, y, z + radii.z * 0.6),
                        radii,
                    },
                    class::VEGETATION,
                    0,
                );
            }
            Layer::Boundary => {
                let hedge = p.profile.boundary == 2;
                let seed = self.config.seed;
                let h = if hedge {
                    1.2 + 1.2 * value_noise(seed, 8, x, y, 40.0)
                } else {
                    0.9 + 1.1 * value_noise(seed, 9, x, y, 40.0)
                };
                let half = Vector::new(8.0, if hedge { 0.5 } else { 0.05 }, h * 0.5);
                let ends_clear = [-1.0f32, 1.0].iter().all(|&e| {
                    let [ex, ey] = along(e * half.x);
                    self.clear_of_streets(ex, ey, 0.2, true)
                });
                if !ends_clear {
                    return;
                }
                push(
                    out,
                    Shape::Box {
                        center: Vector::new(x, y, z + h * 0.5),
                        yaw: p.yaw,
                        half,
                    },
                    if hedge {
                        class::VEGETATION
                    } else {
                        class::FENCE
                    },
                    0,
                );
            }
            Layer::Pole => {
                let h = dice.range(5.5, 8.5);
                let r = dice.range(0.09, 0.15);
                push(
                    out,
                    Shape::Cylinder {
                        base: Vector::new(x, y, z - 0.2),
                        radius: r,
                        height: h + 0.2,
                    },
                    class::POLE,
                    0,
                );
                if let Some(hit) = p.hit {
                    // A lamp arm reaching over the road.
                    let n = [hit.tangent[1] * hit.side, -hit.tangent[0] * hit.side];
                    let arm = 1.6;
                    push(
                        out,
                        Shape::Box {
                            center: Vector::new(
                                x + n[0] * arm * 0.5,
                                y + n[1] * arm * 0.5,
                                z + h - 0.1,
                            ),
                            yaw: n[1].atan2(n[0]),
                            half: Vector::new(arm * 0.5, 0.08, 0.08),
                        },
                        class::POLE,
                        0,
                    );
                }
            }
            Layer::Sign => {
                let h = dice.range(2.1, 2.7);
                push(
                    out,
                    Shape::Cylinder {
                        base: Vector::new(x, y, z - 0.2),
                        radius: 0.045,
                        height: h + 0.2,
                    },
                    class::POLE,
                    0,
                );
                let size = dice.range(0.3, 0.45);
                push(
                    out,
                    Shape::Box {
                        center: Vector::new(x, y, z + h + size),
                        yaw: p.yaw,
                        half: Vector::new(0.03, size, size),
                    },
                    class::TRAFFIC_SIGN,
                    1,
                );
            }
            Layer::Building => {
                let [len, depth] = p.footprint;
                let h = dice.range(4.0, 7.0 + 10.0 * p.profile.urban);
                let corners_clear = [(-0.5f32, -0.5f32), (0.5, -0.5), (-0.5, 0.5), (0.5, 0.5)]
                    .iter()
                    .all(|&(a, b)| {
                        let cx = x + a * len * c - b * depth * s;
                        let cy = y + a * len * s + b * depth * c;
                        self.road
                            .nearest(cx, cy)
                            .is_none_or(|h| h.dist > self.profile(&h).curb_out() + 0.8)
                    });
                if !corners_clear {
                    return;
                }
                push(
                    out,
                    building_box([x, y], z, p.yaw, [len * 0.5, depth * 0.5], h),
                    class::BUILDING,
                    0,
                );
                if dice.chance(0.35) {
                    // An annex at one end.
                    let side = if dice.chance(0.5) { 1.0 } else { -1.0 };
                    let [ax, ay] = along(side * (len * 0.5 + 2.0));
                    let ah = h * dice.range(0.4, 0.8);
                    push(
                        out,
                        building_box([ax, ay], z, p.yaw, [2.5, depth * 0.35], ah),
                        class::BUILDING,
                        1,
                    );
                }
            }
            Layer::Background => {
                if dice.chance(0.35 + 0.5 * p.profile.urban) {
                    let (l, d, h) = (
                        dice.range(10.0, 25.0),
                        dice.range(10.0, 18.0),
                        dice.range(5.0, 18.0),
                    );
                    push(
                        out,
                        building_box([x, y], z, p.yaw, [l * 0.5, d * 0.5], h),
                        class::BUILDING,
                        0,
                    );
                } else {
                    for k in 0..3 {
                        let radii = Vector::new(
                            dice.range(3.0, 7.0),
                            dice.range(3.0, 7.0),
                            dice.range(3.0, 6.0),
                        );
                        let (ox, oy) = (dice.range(-5.0, 5.0), dice.range(-5.0, 5.0));
                        push(
                            out,
                            Shape::Ellipsoid {
                                center: Vector::new(x + ox, y + oy, z + radii.z * 0.8),
                                radii,
                            },
                            class::VEGETATION,
                            k,
                        );
                    }
                }
            }
        }
    }

    /// Appends the moving agents near `center` at `time`, leaving out any within 7 m of it
    /// (the sensor's own vehicle).
    fn agents_near(&self, center: [f32; 2], radius: f32, time: f32, out: &mut Vec<Primitive>) {
        let length = self.road.length();
        if length <= 0.0 {
            return;
        }
        for a in &self.agents {
            let s = (a.start + a.speed * time).rem_euclid(length);
            let Some((p, t)) = self.road.at_arc(s) else {
                continue;
            };
            let lateral = if a.sidewalk {
                match self.road.nearest(p[0], p[1]) {
                    Some(h) => {
                        let prof = self.profile(&RoadHit {
                            side: a.lateral,
                            ..h
                        });
                        a.lateral * (prof.road_half + prof.sidewalk.max(1.2) * 0.5)
                    }
                    None => continue,
                }
            } else {
                a.lateral
            };
            let (x, y) = (p[0] - t[1] * lateral, p[1] + t[0] * lateral);
            let d = (x - center[0]).hypot(y - center[1]);
            if d > radius || d < 7.0 {
                continue;
            }
            let yaw = t[1].atan2(t[0])
                + if a.speed < 0.0 {
                    std::f32::consts::PI
                } else {
                    0.0
                };
            let z = self.ground.height(x, y);
            if a.semantic == class::MOVING_PERSON {
                out.push(Primitive {
                    shape: Shape::Box {
                        center: Vector::new(x, y, z + a.size[2] * 0.5),
                        yaw,
                        half: Vector::new(a.size[0] * 0.5, a.size[1] * 0.5, a.size[2] * 0.5),
                    },
                    semantic: a.semantic,
                    object: a.id,
                });
            } else {
                vehicle(out, [x, y, z], yaw, a.size, a.semantic, a.id);
            }
        }
    }
}

/// A vehicle of length, width, height `size` standing at `at`: a body and a cabin.
fn vehicle(
    out: &mut Vec<Primitive>,
    at: [f32; 3],
    yaw: f32,
    size: [f32; 3],
    semantic: u16,
    object: u64,
) {
    let [x, y, z] = at;
    let [l, w, h] = size;
    let car_like = matches!(semantic, class::CAR | class::MOVING_CAR);
    let body_h = if car_like { h * 0.55 } else { h * 0.85 };
    let clearance = 0.25;
    out.push(Primitive {
        shape: Shape::Box {
            center: Vector::new(x, y, z + clearance + body_h * 0.5),
            yaw,
            half: Vector::new(l * 0.5, w * 0.5, body_h * 0.5),
        },
        semantic,
        object,
    });
    let (s, c) = yaw.sin_cos();
    let cabin_l = if car_like { l * 0.55 } else { l * 0.25 };
    let shift = if car_like {
        -0.05 * l
    } else {
        0.5 * l - 0.5 * cabin_l
    };
    let top_h = h - clearance - body_h;
    if top_h > 0.05 {
        out.push(Primitive {
            shape: Shape::Box {
                center: Vector::new(
                    x + shift * c,
                    y + shift * s,
                    z + clearance + body_h + top_h * 0.5,
                ),
                yaw,
                half: Vector::new(cabin_l * 0.5, w * 0.45, top_h * 0.5),
            },
            semantic,
            object,
        });
    }
}

/// A building block standing on the ground at `z`: `height` tall above it, sunk
/// `BUILDING_FOOTING` metres below (so slopes never show a gap), with horizontal half extents
/// `half` and heading `yaw`.
fn building_box(at: [f32; 2], z: f32, yaw: f32, half: [f32; 2], height: f32) -> Shape {
    Shape::Box {
        center: Vector::new(at[0], at[1], z + height * 0.5 - BUILDING_FOOTING),
        yaw,
        half: Vector::new(half[0], half[1], height * 0.5 + BUILDING_FOOTING),
    }
}

/// Depth (metres) a building's box reaches below the ground.
const BUILDING_FOOTING: f32 = 0.3;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trajectory::Trajectory;

    fn static_world(poses: &[Iso3], seed: u64) -> World {
        let config = WorldConfig {
            seed,
            moving_vehicles_per_km: 0.0,
            moving_people_per_km: 0.0,
        };
        World::new(poses, 1.73, config)
    }

    fn centre(p: &Primitive) -> [f32; 3] {
        let a = p.shape.aabb();
        let c = a.center();
        [c.x, c.y, c.z]
    }

    /// Fraction of `a`'s primitives with a primitive of `b` of the same class within `tol`.
    fn shared(a: &[Primitive], b: &[Primitive], tol: f32) -> f64 {
        let hits = a
            .iter()
            .filter(|p| {
                let c = centre(p);
                b.iter().any(|q| {
                    let d = centre(q);
                    q.semantic == p.semantic
                        && (c[0] - d[0]).hypot(c[1] - d[1]).hypot(c[2] - d[2]) < tol
                })
            })
            .count();
        hits as f64 / a.len().max(1) as f64
    }

    #[test]
    fn the_world_does_not_depend_on_the_driving_direction() {
        let poses = Trajectory::generated("04").lidar_poses();
        let lap: Vec<Iso3> = poses[..900].to_vec();
        let mut reversed = lap.clone();
        reversed.reverse();
        let (a, b) = (static_world(&lap, 3), static_world(&reversed, 3));
        let t = poses[450].translation.vector;
        let at = [t.x as f32, t.y as f32];
        let pa = a.primitives_near(at, 60.0, 0.0);
        let pb = b.primitives_near(at, 60.0, 0.0);
        assert!(pa.len() > 100, "{}", pa.len());
        let rate = shared(&pa, &pb, 0.3);
        assert!(rate > 0.9, "{rate}");
        // Same ground classes on both.
        let same = (0..400)
            .filter(|k| {
                let x = at[0] + (k % 20) as f32 * 3.0 - 30.0;
                let y = at[1] + (k / 20) as f32 * 3.0 - 30.0;
                a.ground_class(x, y) == b.ground_class(x, y)
            })
            .count();
        assert!(same >= 390, "{same} of 400");
    }

    #[test]
    fn places_differ_and_seeds_differ() {
        let poses = Trajectory::generated("00").lidar_poses();
        let world = static_world(&poses, 0);
        let at = |i: usize| {
            let t = poses[i].translation.vector;
            [t.x as f32, t.y as f32]
        };
        let here = world.primitives_near(at(100), 40.0, 0.0);
        let again = world.primitives_near(at(100), 40.0, 99.0);
        assert_eq!(here, again);
        // 80 m further, in the sensor frame of each place: few objects line up.
        let there = world.primitives_near(at(200), 40.0, 0.0);
        let shift = |ps: &[Primitive], o: [f32; 2]| -> Vec<Primitive> {
            ps.iter()
                .map(|p| {
                    let mut q = *p;
                    if let Shape::Box { center, .. } | Shape::Ellipsoid { center, .. } =
                        &mut q.shape
                    {
                        center.x -= o[0];
                        center.y -= o[1];
                    }
                    if let Shape::Cylinder { base, .. } = &mut q.shape {
                        base.x -= o[0];
                        base.y -= o[1];
                    }
                    q
                })
                .collect()
        };
        let rate = shared(&shift(&here, at(100)), &shift(&there, at(200)), 1.0);
        assert!(rate < 0.2, "{rate}");
        let other_seed = static_world(&poses, 1).primitives_near(at(100), 40.0, 0.0);
        assert!(shared(&here, &other_seed, 0.3) < 0.5);
    }
}
