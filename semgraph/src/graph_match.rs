//! Geometric verification of two semantic graphs: the planar rigid motion that lays the
//! most nodes of one graph on nodes of the same class of the other. Hypotheses come from
//! pairs of same-class node correspondences whose distances agree in both graphs (RANSAC
//! with a fixed, seeded budget); the best one is refined by weighted least squares on its
//! one-to-one matches, then again on the matches within a tighter radius, the point-like
//! landmarks (trunks, poles, signs) weighing most. Two scans of one place, however the car
//! turned or shifted between them, share many such nodes; two places rarely do.

use crate::graph::SemanticGraph;
use serde::{Deserialize, Serialize};

/// Settings of [`match_graphs`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MatchConfig {
    /// Nodes of one class closer than this once moved (metres, in the x-y plane) match.
    pub inlier_radius: f32,
    /// Matched nodes differ in height by less than this (metres), once the two scans'
    /// vertical offset (fitted with the motion) is taken out.
    pub max_height_difference: f32,
    /// Two correspondences agree when the distances between their nodes in each graph
    /// differ by less than this (metres).
    pub length_tolerance: f32,
    /// Correspondence pairs whose nodes are closer than this fix no yaw (metres).
    pub min_baseline: f32,
    /// Hypotheses scored at most.
    pub hypotheses: usize,
    /// Correspondence pairs drawn at most to find them.
    pub max_draws: usize,
    /// Nodes farther than this from the sensor are left out (metres, x-y).
    pub max_range: f32,
    /// `class_weight[class]`: what a matched node of each node class counts; 0 leaves the
    /// class out (classes beyond the table count 0).
    pub class_weight: Vec<f32>,
    /// `fit_weight[class]`: what a matched node of each class weighs in the least-squares
    /// fit of the motion (classes beyond the table weigh what their `class_weight` says).
    pub fit_weight: Vec<f32>,
    /// The second fit uses only the matches closer than this under the first (metres).
    pub fit_radius: f32,
}

impl MatchConfig {
    /// 64 hypotheses from at most 2,000 draws (as good as 200 from 8,000 on a validation
    /// world's revisits, in a third of the time). Weights for the SemanticKITTI node classes
    /// (`ClassMap::semantic_kitti`): vehicles
    /// move between visits (0); point-like landmarks fix a place to a few centimetres
    /// (trunk, pole, traffic sign: 1); the centroids of extended classes shift with the
    /// viewpoint (sidewalk, other ground, building, fence, vegetation, terrain: 0.5 as
    /// matches, 0.02 in the fit, so that they steer it only where few point-like landmarks
    /// are matched). The second fit keeps the matches within 0.75 m. On the training
    /// sequences of the generated worlds (pairs of scans up to 3 m apart) the distance the
    /// match measures is then off by 1 cm (median; 5 cm at the 90th percentile), against
    /// 10 cm (29 cm) for one fit with the match weights.
    pub fn semantic_kitti() -> MatchConfig {
        Self::for_node_classes(&crate::ClassMap::semantic_kitti())
    }

    /// The settings of [`MatchConfig::semantic_kitti`] on the node classes of `classes`,
    /// each weighed by its name ([`LandmarkKind::of`]): another dataset's classes (e.g.
    /// [`crate::ClassMap::kitti360`]) get the weights of SemanticKITTI's classes of the same
    /// kind.
    pub fn for_node_classes(classes: &crate::ClassMap) -> MatchConfig {
        let kinds: Vec<LandmarkKind> = classes
            .node_classes()
            .iter()
            .map(|c| LandmarkKind::of(&c.name))
            .collect();
        let weights = |vehicle: f32, point: f32, extended: f32| -> Vec<f32> {
            kinds
                .iter()
                .map(|kind| match kind {
                    LandmarkKind::Vehicle => vehicle,
                    LandmarkKind::Point => point,
                    LandmarkKind::Extended => extended,
                })
                .collect()
        };
        MatchConfig {
            inlier_radius: 1.5,
            max_height_difference: 1.5,
            length_tolerance: 1.0,
            min_baseline: 3.0,
            hypotheses: 64,
            max_draws: 2000,
            max_range: 60.0,
            class_weight: weights(0.0, 1.0, 0.5),
            fit_weight: weights(0.0, 1.0, 0.02),
            fit_radius: 0.75,
        }
    }
}

/// What a node class is as a landmark, by its name.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LandmarkKind {
    /// It moves between visits (car, truck, other vehicles, two-wheelers).
    Vehicle,
    /// A point-like landmark (trunk, pole, traffic sign): its centroid fixes a place.
    Point,
    /// An extended one (building, fence, vegetation, ground classes, ...): its centroid
    /// shifts with the viewpoint.
    Extended,
}

impl LandmarkKind {
    /// The kind of the class `name` (compared as [`crate::class_name_key`]): vehicles and
    /// point-like landmarks by name, every other class extended.
    pub fn of(name: &str) -> LandmarkKind {
        let name = crate::class_name_key(name);
        const VEHICLES: [&str; 9] = [
            "car",
            "truck",
            "other-vehicle",
            "bus",
            "train",
            "bicycle",
            "motorcycle",
            "two-wheeler",
            "trailer",
        ];
        const POINTS: [&str; 4] = ["trunk", "pole", "traffic-sign", "traffic-light"];
        if VEHICLES.contains(&name.as_str()) {
            LandmarkKind::Vehicle
        } else if POINTS.contains(&name.as_str()) {
            LandmarkKind::Point
        } else {
            LandmarkKind::Extended
        }
    }
}

/// The best motion found and what it matches.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct GraphMatch {
    /// Node pairs matched one to one.
    pub matched: usize,
    /// Their summed class weight.
    pub matched_weight: f32,
    /// The summed class weight of the nodes taken part in each graph.
    pub total_weight: [f32; 2],
    /// The motion of the second graph onto the first: rotation about z (radians).
    pub yaw: f32,
    /// ... then translation in x and y (metres).
    pub translation: [f32; 2],
    /// ... and up by this much (metres): the height of the second graph's sensor frame in
    /// the first's, from the matched nodes' heights.
    #[serde(default)]
    pub height: f32,
}

impl GraphMatch {
    /// The share of the lighter graph's weight that is matched, shrunk towards 0 by
    /// `prior` (a weight that sparse graphs must add to before a full match counts as one):
    /// `matched / (min(total) + prior)`.
    pub fn overlap(&self, prior: f32) -> f32 {
        let total = self.total_weight[0].min(self.total_weight[1]) + prior;
        if total > 0.0 {
            self.matched_weight / total
        } else {
            0.0
        }
    }
}

/// A node as the matching sees it.
#[derive(Clone, Copy, Debug)]
struct Landmark {
    x: f32,
    y: f32,
    z: f32,
    class: u8,
    weight: f32,
    fit_weight: f32,
}

/// The nodes of `graph` that take part: a class of positive weight, within range.
fn landmarks(graph: &SemanticGraph, config: &MatchConfig) -> Vec<Landmark> {
    graph
        .nodes
        .iter()
        .filter_map(|n| {
            let weight = config
                .class_weight
                .get(usize::from(n.class))
                .copied()
                .unwrap_or(0.0);
            let fit_weight = config
                .fit_weight
                .get(usize::from(n.class))
                .copied()
                .unwrap_or(weight);
            let (x, y, z) = (n.centroid.x, n.centroid.y, n.centroid.z);
            let near = x.hypot(y) <= config.max_range;
            (weight > 0.0 && near && x.is_finite() && y.is_finite() && z.is_finite()).then_some(
                Landmark {
                    x,
                    y,
                    z,
                    class: n.class,
                    weight,
                    fit_weight,
                },
            )
        })
        .collect()
}

/// A planar rigid motion `p -> R(yaw) p + t`, with the vertical offset `tz` between the two
/// sensor frames (the same place's landmarks can sit metres higher in one scan than in the
/// other: the car's height in the poses drifts between visits, and its pitch differs).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Motion {
    cos: f32,
    sin: f32,
    tx: f32,
    ty: f32,
    tz: f32,
}

impl Motion {
    fn apply(&self, l: &Landmark) -> (f32, f32) {
        (
            self.cos * l.x - self.sin * l.y + self.tx,
            self.sin * l.x + self.cos * l.y + self.ty,
        )
    }

    /// Whether `b`, moved, lies within `radius` of `a` in the plane and within
    /// `max_height` of it in height (its squared planar distance when it does).
    fn close(&self, a: &Landmark, b: &Landmark, radius: f32, max_height: f32) -> Option<f32> {
        let (x, y) = self.apply(b);
        let d2 = (x - a.x).powi(2) + (y - a.y).powi(2);
        (d2 < radius * radius && (b.z + self.tz - a.z).abs() < max_height).then_some(d2)
    }

    /// The motion of the segment `b1 b2` onto `a1 a2`: their directions aligned, their
    /// midpoints on each other.
    fn from_segments(a1: &Landmark, a2: &Landmark, b1: &Landmark, b2: &Landmark) -> Motion {
        let yaw = (a2.y - a1.y).atan2(a2.x - a1.x) - (b2.y - b1.y).atan2(b2.x - b1.x);
        let (sin, cos) = yaw.sin_cos();
        let (mbx, mby) = ((b1.x + b2.x) / 2.0, (b1.y + b2.y) / 2.0);
        Motion {
            cos,
            sin,
            tx: (a1.x + a2.x) / 2.0 - (cos * mbx - sin * mby),
            ty: (a1.y + a2.y) / 2.0 - (sin * mbx + cos * mby),
            tz: ((a1.z - b1.z) + (a2.z - b2.z)) / 2.0,
        }
    }
}

/// A small seeded generator (SplitMix64): the draws are the same on every run.
struct Draws(u64);

impl Draws {
    fn below(&mut self, n: usize) -> usize {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) % n as u64) as usize
    }
}

/// Verifies that `b` shows the place of `a` (see the module documentation). Deterministic:
/// the same graphs give the same match.
///
/// ```
/// use semgraph::{MatchConfig, Node, SemanticGraph, match_graphs};
/// // Four poles, and the same seen from 2 m aside turned by 90 degrees.
/// let poles = [[5.0, 1.0], [9.0, -4.0], [-3.0, 6.0], [12.0, 8.0]];
/// let graph = |f: &dyn Fn([f32; 2]) -> [f32; 2]| SemanticGraph {
///     nodes: poles.iter().map(|&p| { let [x, y] = f(p); Node::centred_box(10, [x, y, 0.0], [0.1; 3], 50) }).collect(),
///     ..Default::default()
/// };
/// let a = graph(&|p| p);
/// let b = graph(&|[x, y]| [y, -(x - 2.0)]);
/// let m = match_graphs(&a, &b, &MatchConfig::semantic_kitti());
/// assert_eq!(m.matched, 4);
/// assert!((m.yaw.to_degrees() - 90.0).abs() < 0.1, "{m:?}");
/// ```
pub fn match_graphs(a: &SemanticGraph, b: &SemanticGraph, config: &MatchConfig) -> GraphMatch {
    let (la, lb) = (landmarks(a, config), landmarks(b, config));
    let total = |l: &[Landmark]| l.iter().map(|n| n.weight).sum::<f32>();
    let mut best = GraphMatch {
        total_weight: [total(&la), total(&lb)],
        ..GraphMatch::default()
    };
    // Every same-class correspondence, grouped by the node of `a`.
    let correspondences: Vec<(usize, usize)> = la
        .iter()
        .enumerate()
        .flat_map(|(i, na)| {
            lb.iter()
                .enumerate()
                .filter(move |(_, nb)| nb.class == na.class)
                .map(move |(j, _)| (i, j))
        })
        .collect();
    if correspondences.len() < 2 {
        return best;
    }
    let score = |m: &Motion| matched_weight(&la, &lb, &correspondences, m, config);
    let mut draws = Draws(correspondences.len() as u64);
    let (mut tried, mut best_motion, mut best_weight) = (0, None, 0.0f32);
    for _ in 0..config.max_draws {
        if tried >= config.hypotheses {
            break;
        }
        let (i1, j1) = correspondences[draws.below(correspondences.len())];
        let (i2, j2) = correspondences[draws.below(correspondences.len())];
        if i1 == i2 || j1 == j2 {
            continue;
        }
        let (a1, a2, b1, b2) = (&la[i1], &la[i2], &lb[j1], &lb[j2]);
        let da = (a2.x - a1.x).hypot(a2.y - a1.y);
        let db = (b2.x - b1.x).hypot(b2.y - b1.y);
        let heights_agree = ((a1.z - b1.z) - (a2.z - b2.z)).abs() < config.max_height_difference;
        if da < config.min_baseline || (da - db).abs() > config.length_tolerance || !heights_agree {
            continue;
        }
        tried += 1;
        let motion = Motion::from_segments(a1, a2, b1, b2);
        let weight = score(&motion);
        if weight > best_weight {
            (best_motion, best_weight) = (Some(motion), weight);
        }
    }
    let Some(coarse) = best_motion else {
        return best;
    };
    let matches = |motion: &Motion, radius: f32| {
        one_to_one(&la, &lb, &correspondences, motion, radius, config)
    };
    let first = refine(&la, &lb, &matches(&coarse, config.inlier_radius)).unwrap_or(coarse);
    let fine = refine(&la, &lb, &matches(&first, config.fit_radius)).unwrap_or(first);
    let pairs = matches(&fine, config.inlier_radius);
    best.matched = pairs.len();
    best.matched_weight = pairs.iter().map(|&(i, _)| la[i].weight).sum();
    best.yaw = fine.sin.atan2(fine.cos);
    best.translation = [fine.tx, fine.ty];
    best.height = fine.tz;
    best
}

/// The summed weight of the nodes of `a` that have a correspondence close under `motion`
/// (each counted once; `correspondences` are grouped by the node of `a`).
fn matched_weight(
    la: &[Landmark],
    lb: &[Landmark],
    correspondences: &[(usize, usize)],
    motion: &Motion,
    config: &MatchConfig,
) -> f32 {
    let mut weight = 0.0;
    let mut last = usize::MAX;
    for &(i, j) in correspondences {
        if i == last {
            continue;
        }
        let close = motion.close(
            &la[i],
            &lb[j],
            config.inlier_radius,
            config.max_height_difference,
        );
        if close.is_some() {
            weight += la[i].weight;
            last = i;
        }
    }
    weight
}

/// The correspondences within `radius` under `motion`, one to one, the closest first.
fn one_to_one(
    la: &[Landmark],
    lb: &[Landmark],
    correspondences: &[(usize, usize)],
    motion: &Motion,
    radius: f32,
    config: &MatchConfig,
) -> Vec<(usize, usize)> {
    let mut close: Vec<(f32, usize, usize)> = correspondences
        .iter()
        .filter_map(|&(i, j)| {
            motion
                .close(&la[i], &lb[j], radius, config.max_height_difference)
                .map(|d2| (d2, i, j))
        })
        .collect();
    close.sort_by(|p, q| p.0.total_cmp(&q.0).then((p.1, p.2).cmp(&(q.1, q.2))));
    let (mut used_a, mut used_b) = (vec![false; la.len()], vec![false; lb.len()]);
    let mut pairs = Vec::new();
    for (_, i, j) in close {
        if !used_a[i] && !used_b[j] {
            (used_a[i], used_b[j]) = (true, true);
            pairs.push((i, j));
        }
    }
    pairs
}

/// The least-squares rigid motion of the matched nodes of `b` onto those of `a`, weighted
/// by their fit weights (2-D Kabsch); `None` with fewer than two pairs or no weight.
fn refine(la: &[Landmark], lb: &[Landmark], pairs: &[(usize, usize)]) -> Option<Motion> {
    let w: f64 = pairs
        .iter()
        .map(|&(i, _)| f64::from(la[i].fit_weight))
        .sum();
    if pairs.len() < 2 || w <= 0.0 {
        return None;
    }
    let mean = |f: &dyn Fn(usize, usize) -> f32| {
        pairs
            .iter()
            .map(|&(i, j)| f64::from(la[i].fit_weight) * f64::from(f(i, j)))
            .sum::<f64>()
            / w
    };
    let (ax, ay) = (mean(&|i, _| la[i].x), mean(&|i, _| la[i].y));
    let tz = mean(&|i, j| la[i].z - lb[j].z);
    let (bx, by) = (mean(&|_, j| lb[j].x), mean(&|_, j| lb[j].y));
    let (mut dot, mut cross) = (0.0, 0.0);
    for &(i, j) in pairs {
        let weight = f64::from(la[i].fit_weight);
        let (px, py) = (f64::from(lb[j].x) - bx, f64::from(lb[j].y) - by);
        let (qx, qy) = (f64::from(la[i].x) - ax, f64::from(la[i].y) - ay);
        dot += weight * (px * qx + py * qy);
        cross += weight * (px * qy - py * qx);
    }
    let yaw = cross.atan2(dot);
    let (sin, cos) = yaw.sin_cos();
    #[allow(clippy::cast_possible_truncation)] // metres and a rotation of one scan
    Some(Motion {
        cos: cos as f32,
        sin: sin as f32,
        tx: (ax - (cos * bx - sin * by)) as f32,
        ty: (ay - (sin * bx + cos * by)) as f32,
        tz: tz as f32,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::graph::Node;
    use rand::{Rng, SeedableRng};

    #[test]
    fn classes_are_weighed_by_name_in_any_dataset() {
        // car, truck, other-vehicle, sidewalk, other-ground, building, fence, vegetation,
        // trunk, terrain, pole, traffic-sign
        let kitti = MatchConfig::semantic_kitti();
        assert_eq!(
            kitti.class_weight,
            [0.0, 0.0, 0.0, 0.5, 0.5, 0.5, 0.5, 0.5, 1.0, 0.5, 1.0, 1.0]
        );
        assert_eq!(kitti.fit_weight[3], 0.02);
        // car, static object, ground, parking, rail track, building, wall, fence, guard
        // rail, bridge, pole, vegetation, traffic sign
        let kitti360 = MatchConfig::for_node_classes(&crate::ClassMap::kitti360());
        assert_eq!(
            kitti360.class_weight,
            [
                0.0, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 1.0, 0.5, 1.0
            ]
        );
        assert_eq!(LandmarkKind::of("Traffic_Sign"), LandmarkKind::Point);
    }

    /// A street's landmarks: 12 trunks, poles and signs, 6 building and vegetation blocks,
    /// 3 parked cars, at random (seeded) within 40 m.
    fn place(seed: u64) -> Vec<(u8, [f32; 3])> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut nodes = Vec::new();
        for (classes, n) in [(&[8u8, 10, 11][..], 12), (&[5, 7][..], 6), (&[0][..], 3)] {
            for _ in 0..n {
                let class = classes[rng.random_range(0..classes.len())];
                let p = [
                    rng.random_range(-40.0..40.0),
                    rng.random_range(-25.0..25.0),
                    rng.random_range(-1.0..3.0),
                ];
                nodes.push((class, p));
            }
        }
        nodes
    }

    /// The graph of `place` seen from `(x, y)` turned by `yaw` degrees, each node moved by
    /// up to `noise` metres, and `dropped` of them unseen.
    fn seen(
        place: &[(u8, [f32; 3])],
        x: f32,
        y: f32,
        yaw: f32,
        noise: f32,
        dropped: usize,
    ) -> SemanticGraph {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(99);
        let (sin, cos) = (-yaw.to_radians()).sin_cos();
        let nodes = place
            .iter()
            .skip(dropped)
            .map(|&(class, [px, py, pz])| {
                let (u, v) = (
                    px - x + rng.random_range(-noise..=noise),
                    py - y + rng.random_range(-noise..=noise),
                );
                Node::centred_box(
                    class,
                    [u * cos - v * sin, u * sin + v * cos, pz],
                    [0.2; 3],
                    50,
                )
            })
            .collect();
        SemanticGraph {
            nodes,
            ..Default::default()
        }
    }

    #[test]
    fn a_reversed_and_shifted_revisit_is_matched_and_another_place_is_not() {
        let config = MatchConfig::semantic_kitti();
        let here = place(1);
        let a = seen(&here, 0.0, 0.0, 0.0, 0.0, 0);
        // Driven the other way, a lane (3.5 m) aside, nodes off by up to 30 cm, 4 unseen.
        let b = seen(&here, 1.0, 3.5, 180.0, 0.3, 4);
        let m = match_graphs(&a, &b, &config);
        // 14 weighted nodes are seen again (the first 4 are not, the 3 cars weigh 0).
        assert!(m.matched >= 13, "{m:?}");
        assert!((m.yaw.to_degrees().abs() - 180.0).abs() < 2.0, "{m:?}");
        let [tx, ty] = m.translation;
        // b's frame is a's turned by 180 degrees about (1, 3.5): b -> a maps the origin to it.
        assert!((tx - 1.0).abs() < 0.3 && (ty - 3.5).abs() < 0.3, "{m:?}");
        assert!(m.height.abs() < 0.05, "{m:?}");
        let elsewhere = seen(&place(2), 0.0, 0.0, 0.0, 0.0, 0);
        let other = match_graphs(&a, &elsewhere, &config);
        assert!(
            other.overlap(2.0) < 0.5 * m.overlap(2.0),
            "{other:?} against {m:?}"
        );
        assert_eq!(match_graphs(&a, &b, &config), m, "deterministic");
    }

    #[test]
    fn a_revisit_seen_metres_higher_is_matched() {
        // The same place, driven the other way, its landmarks 3 m higher in the second
        // scan's frame (the car's height in the poses drifted between the visits).
        let config = MatchConfig::semantic_kitti();
        let here = place(4);
        let a = seen(&here, 0.0, 0.0, 0.0, 0.0, 0);
        let mut b = seen(&here, 1.0, 2.0, 180.0, 0.2, 0);
        for node in &mut b.nodes {
            node.centroid.z += 3.0;
        }
        let m = match_graphs(&a, &b, &config);
        let [tx, ty] = m.translation;
        // 18 weighted nodes (the 3 cars weigh 0).
        assert!(
            m.matched >= 17 && (tx - 1.0).abs() < 0.3 && (ty - 2.0).abs() < 0.3,
            "{m:?}"
        );
        // The second scan's sensor sits 3 m below the first's.
        assert!((m.height + 3.0).abs() < 0.05, "{m:?}");
    }

    #[test]
    fn point_like_landmarks_fix_the_motion_where_extended_centroids_shift() {
        // Driven the other way 2.5 m aside; the centroids of the buildings and vegetation
        // (classes 5 and 7) shift by 0.6 m with the viewpoint, the trunks, poles and signs
        // stay where they are.
        let here = place(5);
        let a = seen(&here, 0.0, 0.0, 0.0, 0.0, 0);
        let mut b = seen(&here, 1.0, 2.5, 180.0, 0.0, 0);
        for node in b.nodes.iter_mut().filter(|n| [5, 7].contains(&n.class)) {
            node.centroid.x += 0.6;
        }
        let error = |config: &MatchConfig| {
            let m = match_graphs(&a, &b, config);
            (m.translation[0] - 1.0).hypot(m.translation[1] - 2.5)
        };
        let fitted = error(&MatchConfig::semantic_kitti());
        assert!(fitted < 0.02, "{fitted}");
        // One fit with every match at its match weight is pulled towards the shift.
        let default = MatchConfig::semantic_kitti();
        let one_fit = MatchConfig {
            fit_weight: default.class_weight.clone(),
            fit_radius: default.inlier_radius,
            ..default
        };
        assert!(error(&one_fit) > 0.05, "{}", error(&one_fit));
    }

    #[test]
    fn graphs_without_landmarks_match_nothing() {
        let config = MatchConfig::semantic_kitti();
        let cars = SemanticGraph {
            nodes: (0..5)
                .map(|k| Node::centred_box(0, [k as f32 * 4.0, 0.0, 0.0], [1.0; 3], 80))
                .collect(),
            ..Default::default()
        };
        let m = match_graphs(&cars, &cars, &config);
        assert_eq!((m.matched, m.total_weight), (0, [0.0, 0.0]));
        assert_eq!(m.overlap(0.0), 0.0);
        let empty = SemanticGraph::default();
        assert_eq!(match_graphs(&empty, &cars, &config).matched, 0);
    }
}
