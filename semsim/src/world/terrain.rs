//! The ground surface: its classes across the street profile, and its shape. The base height
//! follows the trajectory's height (so slopes follow the road); on it, terrain adds the
//! road's camber, the curb step up to the sidewalk and uneven verges and lots.

use super::{REACH, World};
use crate::classes::class;
use crate::noise::value_noise;
use crate::road::RoadHit;
use serde::{Deserialize, Serialize};

use super::profile::{PARKING_WIDTH, Profile};

/// Road camber, curbs and uneven verges.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Terrain {
    /// Whether the ground has this shape; off: the smooth surface through the trajectory.
    pub enabled: bool,
    /// Cross fall of the carriageway from its crown (the path) to its edges: 0.025, the
    /// usual 2.5% of German street design (RASt 06, FGSV 2006).
    pub camber: f32,
    /// Height of the curb between the road and a sidewalk (metres): 0.12, a typical curb
    /// reveal of German residential streets (RASt 06 gives 0.10-0.15 m).
    pub curb_height: f32,
    /// Peak-to-peak unevenness of verges and lots (metres). Assumed: 0.15 m.
    pub roughness: f32,
    /// Horizontal scale of that unevenness (metres). Assumed: 3 m.
    pub roughness_scale: f32,
}

impl Default for Terrain {
    fn default() -> Self {
        Terrain {
            enabled: true,
            camber: 0.025,
            curb_height: 0.12,
            roughness: 0.15,
            roughness_scale: 3.0,
        }
    }
}

/// Largest height (metres) terrain adds to or takes from the base surface.
fn max_offset(t: &Terrain) -> f32 {
    t.camber * 6.0 + t.curb_height + t.roughness
}

/// The class of the ground at distance `d` from the path, in a street of profile `p`.
fn class_across(p: &Profile, d: f32) -> u16 {
    if d < p.road_half {
        if p.parking && d > p.road_half - PARKING_WIDTH {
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
    } else {
        class::TERRAIN
    }
}

impl World {
    /// The raw SemanticKITTI class of the ground at world `(x, y)`.
    pub fn ground_class(&self, x: f32, y: f32) -> u16 {
        self.surface(x, y).1
    }

    /// Ground height at world `(x, y)`.
    pub fn ground_height(&self, x: f32, y: f32) -> f32 {
        self.surface(x, y).0
    }

    /// The ground height under `(x, y)` (objects stand on it).
    pub(super) fn surface_height(&self, x: f32, y: f32) -> f32 {
        self.height_at(x, y).0
    }

    /// Height and class of the ground at `(x, y)`.
    fn surface(&self, x: f32, y: f32) -> (f32, u16) {
        let (h, street) = self.height_at(x, y);
        (h, self.class_of(street.as_ref(), x, y))
    }

    /// Height of the ground at `(x, y)`, and the street there with its profile.
    fn height_at(&self, x: f32, y: f32) -> (f32, Option<(RoadHit, Profile)>) {
        let base = self.ground.height(x, y);
        let street = self.road.nearest(x, y).map(|h| (h, self.profile(&h)));
        let terrain = &self.config.terrain;
        if !terrain.enabled {
            return (base, street);
        }
        let rough = || {
            let n = value_noise(self.config.seed, 70, x, y, terrain.roughness_scale);
            terrain.roughness * (n - 0.5)
        };
        let offset = match &street {
            None => rough(),
            Some((h, p)) => {
                let edge = -terrain.camber * p.road_half;
                let curb = if p.sidewalk > 0.0 {
                    terrain.curb_height
                } else {
                    0.0
                };
                if h.dist < p.road_half {
                    -terrain.camber * h.dist
                } else if h.dist < p.curb_out() {
                    edge + curb
                } else {
                    // Fade the street's level out towards the background.
                    let fade = ((REACH - h.dist) / 10.0).clamp(0.0, 1.0);
                    (edge + curb) * fade + rough()
                }
            }
        };
        (base + offset, street)
    }

    /// The class of the ground at `(x, y)`, on the street (a road hit and its profile) there
    /// if any.
    fn class_of(&self, street: Option<&(RoadHit, Profile)>, x: f32, y: f32) -> u16 {
        let Some((hit, p)) = street else {
            return class::TERRAIN;
        };
        match class_across(p, hit.dist) {
            class::TERRAIN
                if p.urban > 0.75 && value_noise(self.config.seed, 41, x, y, 25.0) > 0.6 =>
            {
                class::OTHER_GROUND
            }
            c => c,
        }
    }

    /// How far (ray parameter) the ground can lie beyond the base surface for a ray of unit
    /// direction `d`: the most terrain lowers the ground, over the ray's descent.
    pub(crate) fn ground_margin(&self, d: [f32; 3]) -> f32 {
        let terrain = &self.config.terrain;
        if terrain.enabled {
            max_offset(terrain) / (-d[2]).max(1e-3)
        } else {
            0.0
        }
    }

    /// Where the ray `o + t d` (unit `d`) meets the smooth base surface, if within `max_t`
    /// plus the ground margin (the start of [`World::ground_hit`]), and whether that cast
    /// converged.
    pub(crate) fn ground_start(&self, o: [f32; 3], d: [f32; 3], max_t: f32) -> Option<(f32, bool)> {
        self.ground.cast(o, d, max_t + self.ground_margin(d))
    }

    /// First hit of the ray `o + t d` with the ground within `max_t`, from its base-surface
    /// hit `t0`: its ray parameter and the class there.
    ///
    /// Terrain refines the base hit on the full surface to 1 cm in height: a first step as
    /// if the ground were level, then secant steps, kept inside the bracket of parameters
    /// known to lie above and below the surface (so a curb's step face is found by
    /// bisection).
    pub(crate) fn ground_hit(
        &self,
        o: [f32; 3],
        d: [f32; 3],
        t0: f32,
        max_t: f32,
    ) -> Option<(f32, u16)> {
        let at = |t: f32| (o[0] + t * d[0], o[1] + t * d[1]);
        let done = |t: f32, street: Option<(RoadHit, Profile)>| {
            let (x, y) = at(t);
            (t > 0.0 && t <= max_t).then(|| (t, self.class_of(street.as_ref(), x, y)))
        };
        if !self.config.terrain.enabled {
            let (x, y) = at(t0);
            return done(t0, self.road.nearest(x, y).map(|h| (h, self.profile(&h))));
        }
        // g(t) > 0: the ray is above the ground.
        let (mut above, mut below) = (0.0f32, f32::INFINITY);
        let mut t = t0;
        let mut last = None;
        let mut previous: Option<(f32, f32)> = None;
        for _ in 0..8 {
            let (x, y) = at(t);
            let (h, street) = self.height_at(x, y);
            last = street;
            let g = o[2] + t * d[2] - h;
            if g.abs() < 0.01 {
                return done(t, street);
            }
            if g > 0.0 {
                above = above.max(t);
            } else {
                below = below.min(t);
            }
            let next = match previous {
                Some((tp, gp)) if (g - gp).abs() > 1e-9 => t - g * (t - tp) / (g - gp),
                _ => (h - o[2]) / d[2],
            };
            previous = Some((t, g));
            t = if below.is_finite() && !(above < next && next < below) {
                0.5 * (above + below)
            } else {
                next
            };
        }
        done(t, last)
    }
}
