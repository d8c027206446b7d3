//! Moving traffic and pedestrians. They follow the path as a function of time from seeded
//! starting points, never tied to a place: a revisit sees other agents, elsewhere.

use super::vehicles::{Paint, vehicle};
use super::{World, WorldConfig, push};
use crate::classes::class;
use crate::noise::Dice;
use crate::road::{Road, RoadHit};
use crate::shapes::{Primitive, Shape};
use parry3d::math::Vector;

/// A moving vehicle or person following the path.
#[derive(Clone, Copy, Debug)]
pub(super) struct Agent {
    id: u64,
    /// Arc length along the path at time 0.
    start: f32,
    /// Signed speed along the path (m/s).
    speed: f32,
    /// Lateral offset (vehicles, metres) or side (people, +-1).
    lateral: f32,
    semantic: u16,
    size: [f32; 3],
    sidewalk: bool,
    paint: Paint,
}

/// The world's agents: `moving_vehicles_per_km` vehicles (cars, trucks, vans) at 6-13 m/s
/// in either lane and `moving_people_per_km` people walking on the sidewalks.
pub(super) fn agents(road: &Road, config: &WorldConfig) -> Vec<Agent> {
    let km = road.length() / 1000.0;
    let mut dice = Dice::new(config.seed ^ 0xa9e7);
    let n_vehicles = (km * config.moving_vehicles_per_km).round() as usize;
    let n_people = (km * config.moving_people_per_km).round() as usize;
    (0..n_vehicles + n_people)
        .map(|k| {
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
            Agent {
                id: 1_000_000 + k as u64,
                start: dice.range(0.0, road.length().max(1.0)),
                speed: if forward { speed } else { -speed },
                lateral,
                semantic,
                size,
                sidewalk: !vehicle,
                paint: Paint::draw(&mut dice),
            }
        })
        .collect()
}

impl World {
    /// Appends the moving agents near `center` at `time`, leaving out any within 7 m of it
    /// (the sensor's own vehicle).
    pub(super) fn agents_near(
        &self,
        center: [f32; 2],
        radius: f32,
        time: f32,
        out: &mut Vec<Primitive>,
    ) {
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
            let z = self.surface_height(x, y);
            if a.semantic == class::MOVING_PERSON {
                push(
                    out,
                    Shape::Box {
                        center: Vector::new(x, y, z + a.size[2] * 0.5),
                        yaw,
                        half: Vector::new(a.size[0] * 0.5, a.size[1] * 0.5, a.size[2] * 0.5),
                    },
                    a.semantic,
                    a.id,
                );
            } else {
                vehicle(out, [x, y, z], yaw, a.size, a.semantic, a.id, a.paint);
            }
        }
    }
}
