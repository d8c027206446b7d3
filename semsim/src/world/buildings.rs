//! Buildings: houses facing the streets (free-standing, or row houses of a few designs) and
//! the blocks and woods of the background.

use super::layers::{Form, Placement, Site, Spot};
use super::{World, push};
use crate::classes::class;
use crate::noise::Dice;
use crate::shapes::{Primitive, Shape};
use parry3d::math::Vector;

/// Depth (metres) a building's box reaches below the ground.
const BUILDING_FOOTING: f32 = 0.3;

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

impl World {
    /// A house behind the property line: on a row-house street, one of the world's designs
    /// in the next slot at the street's setback; elsewhere, a house of random size.
    pub(super) fn building_spot(&self, site: &Site, dice: &mut Dice) -> Option<Spot> {
        let profile = &site.profile;
        if !dice.chance(0.45 + 0.55 * profile.urban) {
            return None;
        }
        if let Some(row) = self.row_street(&site.hit) {
            let slot = self.slot(&site.hit, row.pitch);
            let house = row.house(&slot);
            let centre = profile.property() + row.setback + house.depth * 0.5;
            return Some(Spot {
                at: site.snap_from(slot.closest, centre),
                radius: 0.49 * row.pitch,
                yaw: site.street_yaw(),
                form: Form::House(house),
            });
        }
        let len = dice.range(14.0, 34.0);
        let depth = dice.range(8.0, 15.0);
        let setback = dice.range(0.3, 1.0 + 2.0 * (1.0 - profile.urban));
        let centre = profile.property() + setback + depth * 0.5;
        Some(Spot {
            at: site.snap(centre),
            radius: 0.5 * len.max(depth) + 1.5,
            yaw: site.street_yaw(),
            form: Form::Building([len, depth]),
        })
    }

    /// A block or a small wood beyond the streets' reach.
    pub(super) fn background_spot(
        &self,
        near_street: bool,
        x: f32,
        y: f32,
        dice: &mut Dice,
    ) -> Option<Spot> {
        if near_street || !dice.chance(0.55) {
            return None;
        }
        Some(Spot {
            at: [x, y],
            radius: dice.range(5.0, 10.0),
            yaw: dice.range(0.0, std::f32::consts::PI),
            form: Form::Free,
        })
    }

    /// The house of a placement (and, for some free-standing ones, an annex at one end),
    /// unless a corner would reach onto a sidewalk.
    pub(super) fn build_building(&self, p: Placement, object: u64, out: &mut Vec<Primitive>) {
        let mut dice = p.dice;
        let [x, y] = p.at;
        let (len, depth, h, annex) = match p.form {
            Form::House(house) => (house.frontage, house.depth, house.height, false),
            Form::Building([len, depth]) => (
                len,
                depth,
                dice.range(4.0, 7.0 + 10.0 * p.profile.urban),
                dice.chance(0.35),
            ),
            _ => return,
        };
        let (s, c) = p.yaw.sin_cos();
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
        let z = self.surface_height(x, y);
        push(
            out,
            building_box([x, y], z, p.yaw, [len * 0.5, depth * 0.5], h),
            class::BUILDING,
            object,
        );
        if annex {
            let side = if dice.chance(0.5) { 1.0 } else { -1.0 };
            let d = side * (len * 0.5 + 2.0);
            let ah = h * dice.range(0.4, 0.8);
            push(
                out,
                building_box([x + d * c, y + d * s], z, p.yaw, [2.5, depth * 0.35], ah),
                class::BUILDING,
                object.wrapping_add(1),
            );
        }
    }

    /// A block of buildings (more often in town) or three crowns of a small wood.
    pub(super) fn build_background(&self, p: Placement, object: u64, out: &mut Vec<Primitive>) {
        let mut dice = p.dice;
        let [x, y] = p.at;
        let z = self.surface_height(x, y);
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
                object,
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
                    object.wrapping_add(k),
                );
            }
        }
    }
}
