//! Repetition: real suburbs repeat. Some streets are lined with row houses of a few designs
//! in regular slots at one setback, some are avenues planted at regular spacing with one kind
//! of tree, so that places 20 m or more apart can look alike.
//!
//! A slot is a whole multiple of the street's pitch along the street's direction (taken
//! without its sign, so both directions of travel agree), and a street's parameters come
//! from the 200 m district its path point lies in.

use super::World;
use super::profile::Profile;
use super::vegetation::TreeForm;
use crate::noise::{Dice, cell_hash, floor_i, value_noise};
use crate::road::{RoadHit, unsigned_direction};
use serde::{Deserialize, Serialize};

/// Row houses and avenues.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Repetition {
    /// Whether streets repeat; off: every house and street tree is drawn on its own.
    pub enabled: bool,
    /// Threshold on smooth district noise below which a street is lined with row houses
    /// (0.5: about half of the streets). Assumed: residential KITTI (Karlsruhe's suburbs)
    /// is largely rows of similar houses.
    pub row_street_share: f32,
    /// House designs in a world. Assumed: "a few", as developers build a street from a
    /// handful of plans.
    pub designs: usize,
    /// Threshold on smooth district noise below which a street is an avenue (0.4: about a
    /// third of the streets). Assumed.
    pub avenue_share: f32,
    /// Spacing of avenue trees (metres). Assumed: 10 m, within the 8-12 m commonly
    /// planted for medium-sized street trees.
    pub tree_spacing: f32,
}

impl Default for Repetition {
    fn default() -> Self {
        Repetition {
            enabled: true,
            row_street_share: 0.5,
            designs: 3,
            avenue_share: 0.4,
            tree_spacing: 10.0,
        }
    }
}

/// A house design: frontage along the street, depth and height (metres).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct House {
    pub frontage: f32,
    pub depth: f32,
    pub height: f32,
}

/// Side of a district (metres).
const DISTRICT: f32 = 200.0;
/// Offset of the district grid (metres), so that it does not line up with the round
/// coordinates of generated streets (a street exactly on a district border would change
/// district with rounding).
const DISTRICT_OFFSET: f32 = 73.3;

/// Half the length of the chord that gives a street's direction (metres): long enough to
/// average out the wiggles of a measured path.
const CHORD: f32 = 20.0;

/// A slot of a street: its number, the path point of its centre, and the side of the
/// street (+-1, relative to the street's direction taken without its sign).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Slot {
    pub index: i64,
    pub closest: [f32; 2],
    pub side: i64,
}

/// The slot of the path point `closest` on a grid of `pitch` metres along the unit
/// direction `dir` (its sign ignored) counted from `origin`, on the side `side` of `dir`.
fn slot_along(closest: [f32; 2], dir: [f32; 2], side: f32, origin: [f32; 2], pitch: f32) -> Slot {
    let [tx, ty] = unsigned_direction(dir);
    let side = if tx * dir[0] + ty * dir[1] < 0.0 {
        -side
    } else {
        side
    };
    let u = (closest[0] - origin[0]) * tx + (closest[1] - origin[1]) * ty;
    let k = (u / pitch).round();
    let shift = k * pitch - u;
    Slot {
        index: k as i64,
        closest: [closest[0] + shift * tx, closest[1] + shift * ty],
        side: if side < 0.0 { -1 } else { 1 },
    }
}

/// A street of row houses.
pub(super) struct RowStreet {
    /// Distance from the property line to the houses' fronts.
    pub setback: f32,
    /// Distance between the centres of neighbouring slots.
    pub pitch: f32,
    designs: Vec<House>,
    /// The design most houses of the street follow.
    main: usize,
    district: u64,
}

impl RowStreet {
    /// The house of a slot: mostly the street's main design.
    pub fn house(&self, slot: &Slot) -> House {
        let mut dice = Dice::new(cell_hash(self.district, 65, slot.index, slot.side));
        let n = self.designs.len();
        let design = if dice.chance(0.7) {
            self.main
        } else {
            (dice.next_u64() % n as u64) as usize
        };
        self.designs[design]
    }
}

/// An avenue: trees of one form at one spacing.
pub(super) struct Avenue {
    pub spacing: f32,
    pub tree: TreeForm,
}

impl World {
    /// The district (cell of the district grid) of a path point.
    fn district_cell(p: [f32; 2]) -> (i64, i64) {
        (
            floor_i((p[0] - DISTRICT_OFFSET) / DISTRICT),
            floor_i((p[1] - DISTRICT_OFFSET) / DISTRICT),
        )
    }

    /// The district dice of a road hit's path point for one purpose (`tag`).
    fn district(&self, hit: &RoadHit, tag: u64) -> u64 {
        let (i, j) = Self::district_cell(hit.closest);
        cell_hash(self.config.seed, tag, i, j)
    }

    /// The slot of a road hit on a grid of `pitch` metres along its street, counted from
    /// the corner of its district. The street's direction is the chord of the path 20 m
    /// either way.
    pub(super) fn slot(&self, hit: &RoadHit, pitch: f32) -> Slot {
        let chord = self
            .road
            .at_arc(hit.arc - CHORD)
            .zip(self.road.at_arc(hit.arc + CHORD))
            .map(|((a, _), (b, _))| [b[0] - a[0], b[1] - a[1]]);
        let dir = match chord {
            Some([dx, dy]) if dx.hypot(dy) > CHORD => {
                let l = dx.hypot(dy);
                [dx / l, dy / l]
            }
            _ => hit.tangent,
        };
        // The hit's side is relative to its segment, which the chord may oppose.
        let t = hit.tangent;
        let side = hit.side * (t[0] * dir[0] + t[1] * dir[1]).signum();
        let (i, j) = Self::district_cell(hit.closest);
        let origin = [
            i as f32 * DISTRICT + DISTRICT_OFFSET,
            j as f32 * DISTRICT + DISTRICT_OFFSET,
        ];
        slot_along(hit.closest, dir, side, origin, pitch)
    }

    /// The world's house designs.
    fn house_designs(&self) -> Vec<House> {
        (0..self.config.repetition.designs.max(1) as i64)
            .map(|k| {
                let mut dice = Dice::for_cell(self.config.seed, 62, k, 0);
                House {
                    frontage: dice.range(8.0, 12.0),
                    depth: dice.range(9.0, 12.0),
                    height: dice.range(6.0, 9.5),
                }
            })
            .collect()
    }

    /// The row street a road hit faces, if repetition is on and its street is one.
    pub(super) fn row_street(&self, hit: &RoadHit) -> Option<RowStreet> {
        let rep = &self.config.repetition;
        let [cx, cy] = hit.closest;
        if !rep.enabled || value_noise(self.config.seed, 60, cx, cy, 160.0) >= rep.row_street_share
        {
            return None;
        }
        let district = self.district(hit, 61);
        let mut dice = Dice::new(district);
        let designs = self.house_designs();
        let widest = designs.iter().map(|h| h.frontage).fold(0.0, f32::max);
        let gap = if dice.chance(0.3) {
            0.0
        } else {
            dice.range(1.5, 4.0)
        };
        Some(RowStreet {
            setback: dice.range(2.0, 6.0),
            pitch: widest + gap,
            main: (dice.next_u64() % designs.len() as u64) as usize,
            designs,
            district,
        })
    }

    /// The avenue a road hit faces, if repetition is on, its street is one and the verge is
    /// wide enough for trees.
    pub(super) fn avenue(&self, hit: &RoadHit, profile: &Profile) -> Option<Avenue> {
        let rep = &self.config.repetition;
        let [cx, cy] = hit.closest;
        if !rep.enabled
            || profile.verge < 1.2
            || value_noise(self.config.seed, 63, cx, cy, 160.0) >= rep.avenue_share
        {
            return None;
        }
        let mut dice = Dice::new(self.district(hit, 64));
        Some(Avenue {
            spacing: rep.tree_spacing,
            tree: TreeForm::draw(&mut dice),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slots_are_regular_and_do_not_depend_on_the_direction_of_travel() {
        let t = [0.6, 0.8];
        let o = [200.0, -400.0];
        let along = |s: f32| [o[0] + s * t[0], o[1] + s * t[1]];
        let a = slot_along(along(31.0), t, 1.0, o, 12.0);
        assert_eq!((a.index, a.side), (3, 1));
        let p = a.closest;
        assert!((p[0] - along(36.0)[0]).abs() < 1e-3 && (p[1] - along(36.0)[1]).abs() < 1e-3);
        // Driving the other way, the same place is on the other side of the car.
        let back = slot_along(along(31.0), [-t[0], -t[1]], -1.0, o, 12.0);
        assert_eq!(back, a);
        // Neighbouring slots are one pitch apart.
        let b = slot_along(along(43.5), t, 1.0, o, 12.0);
        assert_eq!(b.index, 4);
        let q = b.closest;
        assert!(((q[0] - p[0]).hypot(q[1] - p[1]) - 12.0).abs() < 1e-3);
    }
}
