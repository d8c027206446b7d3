//! Vegetation: street and lot trees, bushes, and how foliage lets rays in.

use super::layers::{Form, Placement, Site, Spot};
use super::{World, push};
use crate::classes::class;
use crate::noise::Dice;
use crate::shapes::{Primitive, Shape};
use parry3d::math::Vector;
use serde::{Deserialize, Serialize};

/// Foliage that lets part of the rays through to a random depth.
///
/// A ray entering a crown, bush or hedge travels an exponentially distributed depth before
/// it meets a leaf (Beer-Lambert attenuation); when that depth exceeds the chord through
/// the foliage the ray passes through and may hit what lies behind.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PorousVegetation {
    /// Whether foliage is porous; off: a solid surface.
    pub enabled: bool,
    /// Mean free path of a ray in foliage (metres): `1 / (G * LAD)` with the projection
    /// coefficient G = 0.5 of a spherical leaf-angle distribution (Ross 1981, The
    /// Radiation Regime and Architecture of Plant Stands) and an assumed leaf area density
    /// of 1.5 m^2/m^3 for street-tree crowns (published broadleaf crowns mostly lie
    /// between 0.5 and 3): 1.33 m.
    pub mean_free_path: f32,
}

impl Default for PorousVegetation {
    fn default() -> Self {
        PorousVegetation {
            enabled: true,
            mean_free_path: 1.0 / (0.5 * 1.5),
        }
    }
}

/// The dimensions of a tree: trunk radius and height below the crown, crown semi-axes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct TreeForm {
    pub trunk_radius: f32,
    pub trunk_height: f32,
    pub crown: [f32; 3],
}

impl TreeForm {
    /// A tree of random dimensions.
    pub fn draw(dice: &mut Dice) -> TreeForm {
        TreeForm {
            trunk_radius: dice.range(0.14, 0.32),
            trunk_height: dice.range(2.0, 4.0),
            crown: [
                dice.range(1.6, 3.4),
                dice.range(1.6, 3.4),
                dice.range(1.5, 3.2),
            ],
        }
    }
}

impl World {
    /// A street tree in a wide verge (at regular spacing along avenues), or now and then a
    /// tree in a lot.
    pub(super) fn tree_spot(&self, site: &Site, dice: &mut Dice) -> Option<Spot> {
        let profile = &site.profile;
        let dist = site.hit.dist;
        if let Some(avenue) = self.avenue(&site.hit, profile) {
            if dist < profile.curb_out() || dist > profile.property() + 8.0 {
                return None;
            }
            let slot = self.slot(&site.hit, avenue.spacing);
            return Some(Spot {
                at: site.snap_from(slot.closest, profile.curb_out() + profile.verge * 0.5),
                radius: 0.49 * avenue.spacing,
                yaw: 0.0,
                form: Form::Tree(avenue.tree),
            });
        }
        let in_verge =
            profile.verge > 2.2 && dist > profile.curb_out() && dist < profile.property() + 2.0;
        if in_verge && dice.chance(0.35) {
            Some(Spot {
                at: site.snap(profile.curb_out() + profile.verge * 0.5),
                radius: dice.range(2.5, 4.0),
                yaw: 0.0,
                form: Form::Free,
            })
        } else if dist > profile.property() + 1.5 && dice.chance(0.15 - 0.1 * profile.urban) {
            Some(Spot {
                at: [site.x, site.y],
                radius: dice.range(2.5, 4.5),
                yaw: 0.0,
                form: Form::Free,
            })
        } else {
            None
        }
    }

    /// A bush beyond the sidewalk, more of them in the country.
    pub(super) fn bush_spot(&self, site: &Site, dice: &mut Dice) -> Option<Spot> {
        let profile = &site.profile;
        if site.hit.dist < profile.curb_out() + 0.6
            || !dice.chance(0.12 + 0.1 * (1.0 - profile.urban))
        {
            return None;
        }
        Some(Spot {
            at: [site.x, site.y],
            radius: 0.0,
            yaw: 0.0,
            form: Form::Free,
        })
    }

    /// A trunk and its crown.
    pub(super) fn build_tree(&self, p: Placement, object: u64, out: &mut Vec<Primitive>) {
        let mut dice = p.dice;
        let form = match p.form {
            Form::Tree(form) => form,
            _ => TreeForm::draw(&mut dice),
        };
        let [x, y] = p.at;
        let z = self.surface_height(x, y);
        let crown = Vector::from(form.crown);
        push(
            out,
            Shape::Cylinder {
                base: Vector::new(x, y, z - 0.2),
                radius: form.trunk_radius,
                height: form.trunk_height + crown.z * 0.5 + 0.2,
            },
            class::TRUNK,
            object,
        );
        push(
            out,
            Shape::Ellipsoid {
                center: Vector::new(x, y, z + form.trunk_height + crown.z * 0.8),
                radii: crown,
            },
            class::VEGETATION,
            object.wrapping_add(1),
        );
    }

    /// A bush, unless it would reach onto a street.
    pub(super) fn build_bush(&self, p: Placement, object: u64, out: &mut Vec<Primitive>) {
        let mut dice = p.dice;
        let [x, y] = p.at;
        let radii = Vector::new(
            dice.range(0.8, 2.4),
            dice.range(0.8, 2.4),
            dice.range(0.5, 1.4),
        );
        if !self.clear_of_streets(x, y, radii.x.max(radii.y), true) {
            return;
        }
        let z = self.surface_height(x, y);
        push(
            out,
            Shape::Ellipsoid {
                center: Vector::new(x, y, z + radii.z * 0.6),
                radii,
            },
            class::VEGETATION,
            object,
        );
    }
}
