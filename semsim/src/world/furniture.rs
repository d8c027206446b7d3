//! Street furniture and property lines: lamp poles, traffic signs, fences and hedges.

use super::layers::{Form, Placement, Site, Spot};
use super::{World, push};
use crate::classes::class;
use crate::noise::{Dice, value_noise};
use crate::shapes::{Primitive, Shape};
use parry3d::math::Vector;

/// With probability `chance`, a spot `inset` metres beyond the road edge of a site near the
/// street, keeping others `radius` metres away.
fn edge_spot(site: &Site, dice: &mut Dice, chance: f32, inset: f32, radius: f32) -> Option<Spot> {
    if site.hit.dist > site.profile.curb_out() + 6.0 || !dice.chance(chance) {
        return None;
    }
    Some(Spot {
        at: site.snap(site.profile.road_half + inset),
        radius,
        yaw: site.street_yaw(),
        form: Form::Free,
    })
}

impl World {
    /// A fence or hedge section along the property line, where the side has one.
    pub(super) fn boundary_spot(&self, site: &Site) -> Option<Spot> {
        let profile = &site.profile;
        if profile.boundary == 0 || site.hit.dist > profile.property() + 12.0 {
            return None;
        }
        Some(Spot {
            at: site.snap(profile.property() + 0.3),
            radius: 0.0,
            yaw: site.street_yaw(),
            form: Form::Free,
        })
    }

    /// A lamp pole at the road edge, in 85% of the cells near a street.
    pub(super) fn pole_spot(&self, site: &Site, dice: &mut Dice) -> Option<Spot> {
        edge_spot(site, dice, 0.85, 0.5, 10.0)
    }

    /// A traffic sign at the road edge, in 55% of the cells near a street.
    pub(super) fn sign_spot(&self, site: &Site, dice: &mut Dice) -> Option<Spot> {
        edge_spot(site, dice, 0.55, 0.9, 7.0)
    }

    /// A 16 m section of fence or hedge, unless one of its ends would reach a street.
    pub(super) fn build_boundary(&self, p: Placement, object: u64, out: &mut Vec<Primitive>) {
        let [x, y] = p.at;
        let hedge = p.profile.boundary == 2;
        let seed = self.config.seed;
        let h = if hedge {
            1.2 + 1.2 * value_noise(seed, 8, x, y, 40.0)
        } else {
            0.9 + 1.1 * value_noise(seed, 9, x, y, 40.0)
        };
        let half = Vector::new(8.0, if hedge { 0.5 } else { 0.05 }, h * 0.5);
        let (s, c) = p.yaw.sin_cos();
        let ends_clear = [-1.0f32, 1.0].iter().all(|&e| {
            let (ex, ey) = (x + e * half.x * c, y + e * half.x * s);
            self.clear_of_streets(ex, ey, 0.2, true)
        });
        if !ends_clear {
            return;
        }
        let z = self.surface_height(x, y);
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
            object,
        );
    }

    /// A lamp pole with its arm reaching over the road.
    pub(super) fn build_pole(&self, p: Placement, object: u64, out: &mut Vec<Primitive>) {
        let mut dice = p.dice;
        let [x, y] = p.at;
        let z = self.surface_height(x, y);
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
            object,
        );
        if let Some(hit) = p.hit {
            let n = [hit.tangent[1] * hit.side, -hit.tangent[0] * hit.side];
            let arm = 1.6;
            push(
                out,
                Shape::Box {
                    center: Vector::new(x + n[0] * arm * 0.5, y + n[1] * arm * 0.5, z + h - 0.1),
                    yaw: n[1].atan2(n[0]),
                    half: Vector::new(arm * 0.5, 0.08, 0.08),
                },
                class::POLE,
                object,
            );
        }
    }

    /// A sign post and its plate.
    pub(super) fn build_sign(&self, p: Placement, object: u64, out: &mut Vec<Primitive>) {
        let mut dice = p.dice;
        let [x, y] = p.at;
        let z = self.surface_height(x, y);
        let h = dice.range(2.1, 2.7);
        push(
            out,
            Shape::Cylinder {
                base: Vector::new(x, y, z - 0.2),
                radius: 0.045,
                height: h + 0.2,
            },
            class::POLE,
            object,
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
            object.wrapping_add(1),
        );
    }
}
