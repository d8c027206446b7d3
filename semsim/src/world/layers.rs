//! Placement layers: each kind of object is placed from its own grid of hashed cells. A cell
//! proposes one object at a random point, snapped to the street it faces by the layer's rule
//! (in the module of its concept); overlapping proposals are resolved by priority, locally,
//! so every part of the world gets the same answer whichever region is asked for.

use super::World;
use super::profile::Profile;
use super::repetition::House;
use super::vegetation::TreeForm;
use crate::noise::{Dice, cell_hash};
use crate::road::{RoadHit, unsigned_direction};
use crate::shapes::Primitive;
use rustc_hash::FxHashMap as HashMap;

/// Layers of objects, each on its own grid of cells.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Layer {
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
    pub(super) const ALL: [Layer; 8] = [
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
            Layer::Tree => 6.0,
            Layer::Bush => 0.0,
            Layer::Boundary => 0.0,
            Layer::Pole => 11.0,
            Layer::Sign => 8.0,
            Layer::Building => 20.0,
            Layer::Background => 10.0,
        }
    }

    /// Whether overlaps are resolved in full priority order ([`World::wins`]: dense
    /// packing, long building frontage) rather than by the one-step rule (sparser, for
    /// street furniture and trees).
    fn packed(self) -> bool {
        self == Layer::Building
    }

    fn tag(self) -> u64 {
        self as u64 + 1
    }
}

/// A candidate place of a cell: its random point, the street it faces and that side's
/// profile.
pub(super) struct Site {
    /// The cell's random point.
    pub x: f32,
    /// The cell's random point.
    pub y: f32,
    /// The nearest street.
    pub hit: RoadHit,
    /// Its profile on the point's side.
    pub profile: Profile,
}

impl Site {
    /// The point `lateral` metres out from the street's path on the site's side, level
    /// with `closest` (a path point; the site's own by default).
    pub fn snap_from(&self, closest: [f32; 2], lateral: f32) -> [f32; 2] {
        let n = self.outward();
        [closest[0] + lateral * n[0], closest[1] + lateral * n[1]]
    }

    /// The point `lateral` metres out from the street's path, level with the site.
    pub fn snap(&self, lateral: f32) -> [f32; 2] {
        self.snap_from(self.hit.closest, lateral)
    }

    /// Unit normal from the path towards the site's side.
    pub fn outward(&self) -> [f32; 2] {
        let t = self.hit.tangent;
        [-t[1] * self.hit.side, t[0] * self.hit.side]
    }

    /// Heading of the street, without its sense (so both directions of travel agree).
    pub fn street_yaw(&self) -> f32 {
        let [tx, ty] = unsigned_direction(self.hit.tangent);
        ty.atan2(tx)
    }
}

/// What a layer's rule decided for a cell: where its object stands, how far it keeps others
/// away, its heading, and its form when the rule fixes it.
pub(super) struct Spot {
    pub at: [f32; 2],
    pub radius: f32,
    pub yaw: f32,
    pub form: Form,
}

/// The form of a placed object, when its placement rule fixes it.
#[derive(Clone, Copy, Debug)]
pub(super) enum Form {
    /// Drawn from the cell's dice when built.
    Free,
    /// A free-standing building with this footprint (length along the street, depth).
    Building([f32; 2]),
    /// A row house of one of the world's designs.
    House(House),
    /// An avenue tree of its street's planting.
    Tree(TreeForm),
}

/// One placed object: where it stands and the dice that shapes it.
#[derive(Clone, Debug)]
pub(super) struct Placement {
    pub at: [f32; 2],
    pub radius: f32,
    pub priority: u64,
    pub yaw: f32,
    pub form: Form,
    pub hit: Option<RoadHit>,
    pub profile: Profile,
    pub dice: Dice,
}

/// Placements of a layer computed so far in one query.
type Cache = HashMap<(i64, i64), Option<Placement>>;

impl World {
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
            let spot = self.background_spot(hit.is_some(), x, y, &mut dice)?;
            return Some(Placement {
                at: spot.at,
                radius: spot.radius,
                priority,
                yaw: spot.yaw,
                form: spot.form,
                hit: None,
                profile: self.background_profile(x, y),
                dice,
            });
        }
        let hit = hit?;
        let site = Site {
            x,
            y,
            hit,
            profile: self.profile(&hit),
        };
        let spot = match layer {
            Layer::Parked => self.parking_spot(&site),
            Layer::Tree => self.tree_spot(&site, &mut dice),
            Layer::Bush => self.bush_spot(&site, &mut dice),
            Layer::Boundary => self.boundary_spot(&site),
            Layer::Pole => self.pole_spot(&site, &mut dice),
            Layer::Sign => self.sign_spot(&site, &mut dice),
            Layer::Building => self.building_spot(&site, &mut dice),
            Layer::Background => None,
        }?;
        // The snapped place must not stand on any street's carriageway (or sidewalk).
        let clear = match layer {
            Layer::Parked => self.clear_of_streets(spot.at[0], spot.at[1], -2.4, false),
            Layer::Pole | Layer::Sign => self.clear_of_streets(spot.at[0], spot.at[1], 0.3, false),
            _ => self.clear_of_streets(spot.at[0], spot.at[1], 0.3, true),
        };
        clear.then_some(Placement {
            at: spot.at,
            radius: spot.radius,
            priority,
            yaw: spot.yaw,
            form: spot.form,
            hit: Some(hit),
            profile: site.profile,
            dice,
        })
    }

    /// Appends the objects of one layer standing within `radius` of `center` at `time`.
    pub(super) fn layer_near(
        &self,
        layer: Layer,
        center: [f32; 2],
        radius: f32,
        time: f32,
        out: &mut Vec<Primitive>,
    ) {
        let cell = layer.cell();
        let reach = radius + layer.max_radius() + 10.0;
        let lo = (
            ((center[0] - reach) / cell).floor() as i64,
            ((center[1] - reach) / cell).floor() as i64,
        );
        let hi = (
            ((center[0] + reach) / cell).floor() as i64,
            ((center[1] + reach) / cell).floor() as i64,
        );
        let rings = (2.0 * layer.max_radius() / cell).ceil() as i64;
        let mut cache = Cache::default();
        let mut won: HashMap<(i64, i64), bool> = HashMap::default();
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
                        !self.rivals(layer, &p, ix, iy, rings, &mut cache).is_empty()
                    };
                if lost {
                    continue;
                }
                let object = cell_hash(self.config.seed, layer.tag() << 32, ix, iy);
                self.build(layer, p, object, time, out);
            }
        }
    }

    /// Turns a placement into primitives.
    fn build(&self, layer: Layer, p: Placement, object: u64, time: f32, out: &mut Vec<Primitive>) {
        match layer {
            Layer::Parked => self.build_parked(p, object, time, out),
            Layer::Tree => self.build_tree(p, object, out),
            Layer::Bush => self.build_bush(p, object, out),
            Layer::Boundary => self.build_boundary(p, object, out),
            Layer::Pole => self.build_pole(p, object, out),
            Layer::Sign => self.build_sign(p, object, out),
            Layer::Building => self.build_building(p, object, out),
            Layer::Background => self.build_background(p, object, out),
        }
    }

    /// Whether the placement of cell `(ix, iy)` stands: it exists and no placement of
    /// higher priority that stands overlaps it. This is the outcome of placing objects one
    /// by one in order of priority, skipping those that overlap one already placed, but
    /// computed locally (only chains of rising priority are followed).
    fn wins(
        &self,
        layer: Layer,
        ix: i64,
        iy: i64,
        rings: i64,
        cache: &mut Cache,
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

    /// The neighbouring placements (priority, cell) within `rings` cells of `(ix, iy)` that
    /// have a higher priority than `p` and overlap it.
    fn rivals(
        &self,
        layer: Layer,
        p: &Placement,
        ix: i64,
        iy: i64,
        rings: i64,
        cache: &mut Cache,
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
}
