//! Parked cars: spots along parking strips, each occupied or free over time.
//!
//! Each spot alternates between occupied and free, with exponentially distributed stays (a
//! two-state Markov process, started in its stationary state at the sequence's time 0), so a
//! revisit minutes later sees most but not all of the same cars, and one an hour later sees
//! about as many cars, in other places. A new stay brings a new car.

use super::World;
use super::layers::{Form, Placement, Site, Spot};
use super::vehicles::{Paint, vehicle};
use crate::classes::class;
use crate::noise::{Dice, mix};
use crate::shapes::Primitive;
use serde::{Deserialize, Serialize};

/// Parked cars and how they change between visits.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ParkedCars {
    /// Share of the time a spot is taken (the stationary occupancy). Source: 0.65 is the
    /// simulator's earlier fixed share of taken spots (chosen with the class mix of KITTI
    /// 00's parked cars); parking studies report 0.6-0.9 for residential streets.
    pub occupancy: f32,
    /// Whether cars come and go with time; off: every spot is taken or free for good.
    pub turnover: bool,
    /// Mean time a car stays parked (seconds). Assumed: 2 hours (7,200 s), the order of
    /// mean on-street parking durations in parking surveys; free periods then last
    /// `mean_stay_s * (1 - occupancy) / occupancy` on average.
    pub mean_stay_s: f32,
}

impl Default for ParkedCars {
    fn default() -> Self {
        ParkedCars {
            occupancy: 0.65,
            turnover: true,
            mean_stay_s: 7200.0,
        }
    }
}

impl ParkedCars {
    /// The probability that a spot taken at some time is free `elapsed` seconds later:
    /// `(1 - p) (1 - exp(-elapsed (1 / stay + 1 / free)))` for the two-state process.
    pub fn vacated_probability(&self, elapsed: f32) -> f32 {
        if !self.turnover {
            return 0.0;
        }
        let p = self.occupancy.clamp(1e-6, 1.0 - 1e-6);
        let free = self.mean_stay_s * (1.0 - p) / p;
        let rate = 1.0 / self.mean_stay_s + 1.0 / free;
        (1.0 - p) * (1.0 - (-elapsed * rate).exp())
    }

    /// Which car (a stay number) occupies the spot of `seed` at `time` seconds, if any.
    pub(super) fn occupant(&self, seed: u64, time: f32) -> Option<u64> {
        let mut dice = Dice::new(seed);
        let mut occupied = dice.chance(self.occupancy);
        if !self.turnover {
            return occupied.then_some(0);
        }
        let p = self.occupancy.clamp(1e-6, 1.0 - 1e-6);
        let (stay, free) = (self.mean_stay_s, self.mean_stay_s * (1.0 - p) / p);
        let mut t = 0.0f32;
        let mut stays = 0u64;
        loop {
            // Exponential durations; at time 0 the remaining part of a stay has the same
            // law (memorylessness), so the process is stationary from the start.
            let mean = if occupied { stay } else { free };
            t += -mean * (1.0 - dice.unit()).ln();
            if t > time {
                return occupied.then_some(stays);
            }
            occupied = !occupied;
            stays += u64::from(occupied);
        }
    }
}

/// No parking within this distance (metres) of a crossing or joining street.
const CLEAR_OF_JUNCTIONS: f32 = 16.0;

impl World {
    /// A parking spot on the strip of the site's side, away from junctions.
    pub(super) fn parking_spot(&self, site: &Site) -> Option<Spot> {
        let profile = &site.profile;
        if !profile.parking || site.hit.dist > profile.curb_out() + 3.0 {
            return None;
        }
        let at = site.snap(profile.road_half - 1.15);
        if self
            .road
            .crossing_within(at[0], at[1], site.hit.tangent, CLEAR_OF_JUNCTIONS)
        {
            return None;
        }
        Some(Spot {
            at,
            radius: 3.0,
            yaw: site.street_yaw(),
            form: Form::Free,
        })
    }

    /// The car parked in the spot at `time`, if the spot is taken then.
    pub(super) fn build_parked(
        &self,
        p: Placement,
        object: u64,
        time: f32,
        out: &mut Vec<Primitive>,
    ) {
        let mut dice = p.dice;
        let Some(stay) = self.config.parked_cars.occupant(dice.next_u64(), time) else {
            return;
        };
        let mut dice = Dice::new(mix(dice.next_u64() ^ stay));
        let [x, y] = p.at;
        let z = self.surface_height(x, y);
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
        // A new car also stands a little differently in its spot.
        let shift = dice.range(-0.6, 0.6);
        let (s, c) = p.yaw.sin_cos();
        let paint = Paint::draw(&mut dice);
        vehicle(
            out,
            [x + shift * c, y + shift * s, z],
            p.yaw + flip,
            [l, w, h],
            semantic,
            object.wrapping_add(stay << 40),
            paint,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spots_are_taken_at_the_configured_rate_and_turn_over_as_predicted() {
        let config = ParkedCars::default();
        let n = 20_000u64;
        let taken =
            |t: f32| -> Vec<Option<u64>> { (0..n).map(|s| config.occupant(mix(s), t)).collect() };
        let (early, late) = (taken(60.0), taken(3660.0));
        let share = early.iter().filter(|o| o.is_some()).count() as f32 / n as f32;
        let sigma = (0.65f32 * 0.35 / n as f32).sqrt();
        assert!((share - 0.65).abs() < 4.0 * sigma, "{share}");
        let present = early.iter().filter(|o| o.is_some()).count();
        let vacated = early
            .iter()
            .zip(&late)
            .filter(|(a, b)| a.is_some() && b.is_none())
            .count();
        let rate = vacated as f32 / present as f32;
        let expected = config.vacated_probability(3600.0);
        let sigma = (expected * (1.0 - expected) / present as f32).sqrt();
        assert!(
            (rate - expected).abs() < 4.0 * sigma,
            "{rate} vs {expected}"
        );
        // A minute later nearly every car is still the same one.
        let minute = taken(120.0);
        let same = early
            .iter()
            .zip(&minute)
            .filter(|(a, b)| a.is_some() && a == b)
            .count();
        assert!(same as f32 / present as f32 > 0.98, "{same} of {present}");
        // Without turnover nothing changes.
        let fixed = ParkedCars {
            turnover: false,
            ..config
        };
        assert!((0..1000).all(|s| fixed.occupant(s, 0.0) == fixed.occupant(s, 1e5)));
        assert_eq!(fixed.vacated_probability(3600.0), 0.0);
    }
}
