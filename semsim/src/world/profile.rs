//! The street profile: the cross-section of a street at a place (carriageway, parking strip,
//! sidewalk, verge, property line), from smooth noise of world position.

use super::World;
use crate::classes::class;
use crate::noise::value_noise;
use crate::road::{Road, RoadHit};

/// The street cross-section on one side of a place.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Profile {
    /// Half width of the carriageway (metres from the path).
    pub road_half: f32,
    /// Whether the side has a parking strip inside the road edge.
    pub parking: bool,
    /// Sidewalk width (0: none).
    pub sidewalk: f32,
    /// Verge width between the sidewalk and the property line.
    pub verge: f32,
    /// Ground class of the verge.
    pub verge_class: u16,
    /// 0 (fields, parks) to 1 (dense houses).
    pub urban: f32,
    /// Property line: 0 nothing, 1 fence, 2 hedge.
    pub boundary: u8,
}

/// Width of the parking strip inside the road edge (metres).
pub(super) const PARKING_WIDTH: f32 = 2.3;

impl Profile {
    /// Distance from the path to the outer sidewalk edge.
    pub fn curb_out(&self) -> f32 {
        self.road_half + self.sidewalk
    }

    /// Distance from the path to the property line.
    pub fn property(&self) -> f32 {
        self.road_half + self.sidewalk + self.verge
    }

    /// The profile of a side from its noise values.
    fn from_noise(n: &ProfileNoise) -> Profile {
        let [
            road,
            sidewalk_n,
            urban,
            verge,
            verge_class,
            boundary,
            parking,
        ] = *n;
        let sidewalk = if sidewalk_n < 0.22 {
            0.0
        } else {
            1.6 + 2.2 * sidewalk_n
        };
        Profile {
            road_half: 3.6 + 1.8 * road,
            parking: parking > 0.58,
            sidewalk,
            verge: 0.8 + 6.0 * verge * (1.2 - urban),
            verge_class: if verge_class > 0.85 {
                class::OTHER_GROUND
            } else {
                class::TERRAIN
            },
            urban,
            boundary: if boundary < 0.3 {
                0
            } else if boundary < 0.55 {
                1
            } else {
                2
            },
        }
    }

    /// A profile for the background (beyond the streets).
    fn background(seed: u64, x: f32, y: f32) -> Profile {
        Profile {
            road_half: 0.0,
            parking: false,
            sidewalk: 0.0,
            verge: 0.0,
            verge_class: class::TERRAIN,
            urban: value_noise(seed, 3, x, y, 110.0),
            boundary: 0,
        }
    }
}

/// The smooth noise values a profile is made of: road width, sidewalk, urbanity, verge,
/// verge class, boundary and parking.
pub(super) type ProfileNoise = [f32; 7];

/// The noise values of the side of the street whose outward normal is `normal` at the path
/// point `closest`: the road width from the path point, the rest from a point 15 m out on
/// that side.
fn noise_at(seed: u64, closest: [f32; 2], normal: [f32; 2]) -> ProfileNoise {
    let [cx, cy] = closest;
    let (sx, sy) = (cx + 15.0 * normal[0], cy + 15.0 * normal[1]);
    let f = |layer: u64, scale: f32| value_noise(seed, layer, sx, sy, scale);
    [
        value_noise(seed, 1, cx, cy, 90.0),
        f(2, 70.0),
        f(3, 110.0),
        f(4, 60.0),
        f(5, 50.0),
        f(6, 55.0),
        f(7, 80.0),
    ]
}

/// The profile noise of both sides (left, right) at every sample of the road.
pub(super) fn sample_noise(road: &Road, seed: u64) -> Vec<[ProfileNoise; 2]> {
    (0..road.samples().len())
        .map(|i| {
            let (p, t) = road.sample_frame(i);
            let left = [-t[1], t[0]];
            [
                noise_at(seed, p, left),
                noise_at(seed, p, [-left[0], -left[1]]),
            ]
        })
        .collect()
}

impl World {
    /// The street profile on the side of a road hit, from the noise interpolated between
    /// the samples of its segment.
    pub(super) fn profile(&self, hit: &RoadHit) -> Profile {
        let side = usize::from(hit.side < 0.0);
        let s = hit.segment as usize;
        let (a, b) = (
            &self.profile_noise[s][side],
            &self.profile_noise[s + 1][side],
        );
        let n: ProfileNoise = std::array::from_fn(|k| a[k] + (b[k] - a[k]) * hit.along);
        Profile::from_noise(&n)
    }

    /// The profile of a place beyond the streets.
    pub(super) fn background_profile(&self, x: f32, y: f32) -> Profile {
        Profile::background(self.config.seed, x, y)
    }

    /// Whether `(x, y)` is at least `margin` metres beyond the carriageway (with
    /// `past_sidewalk`: beyond the sidewalk) of the nearest street.
    pub(super) fn clear_of_streets(
        &self,
        x: f32,
        y: f32,
        margin: f32,
        past_sidewalk: bool,
    ) -> bool {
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
}
