//! From a labelled scan to its semantic graph, as the paper's pipeline builds it.

use crate::cells::{Cell, Cells, aabb_distance_sq, glam_vec, point_aabb_distance_sq};
use crate::classes::{ClassMap, Segmentation};
use crate::cluster::euclidean_clusters;
use crate::fpfh::fpfh_descriptor;
use crate::graph::{Edge, Node, SemanticGraph};
use crate::math::{Aabb, Iso3, Point3, is_finite_point};
use crate::scan::LabelledScan;
use std::collections::BTreeMap;

/// The geometric descriptor attached to each node.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub enum Descriptor {
    /// Only the bounding box (the paper's default geometry).
    #[default]
    BoundingBox,
    /// The box plus a 33-d FPFH at the centroid (the paper's geometry ablation).
    Fpfh,
}

/// How the distance between two nodes that decides their edge is measured.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum EdgeRule {
    /// SG_PR's (`data_process/gen_label_graph.py`): between the point of each node nearest
    /// the midpoint of the two centroids (in double precision).
    SgPr,
    /// Between the two nodes' closest points.
    ClosestPoints,
}

/// Options of [`build_graph`].
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct GraphConfig {
    /// Raw labels -> node classes and their clustering parameters.
    pub class_map: ClassMap,
    /// Nodes closer than this (metres, by [`GraphConfig::edge_rule`]) share an edge.
    pub edge_distance: f32,
    /// How that distance is measured.
    pub edge_rule: EdgeRule,
    /// Per-node geometric descriptor.
    pub descriptor: Descriptor,
}

impl Default for GraphConfig {
    /// SemanticKITTI classes, SG_PR's 5 m edges, boxes only.
    fn default() -> Self {
        GraphConfig {
            class_map: ClassMap::semantic_kitti(),
            edge_distance: 5.0,
            edge_rule: EdgeRule::SgPr,
            descriptor: Descriptor::BoundingBox,
        }
    }
}

/// Builds the semantic graph of a labelled scan.
///
/// For each node class in order: points with an instance id are grouped by id (groups below
/// the map's `instance_min_points` dropped), the others are split by Euclidean clustering
/// with the class's tolerance and size limits. Each group becomes a node (centroid, box,
/// point count); nodes within `edge_distance` of each other (by the config's [`EdgeRule`]) are
/// joined with weight `1 - d / edge_distance`. An empty scan gives an empty graph; points that are not
/// finite are left out.
///
/// ```
/// use semgraph::{build_graph, GraphConfig, Label, LabelledScan, Scan};
/// // 30 points of one car instance (raw class 10, instance 1) along a line.
/// let xyz: Vec<[f32; 3]> = (0..30).map(|i| [i as f32 * 0.1, 0.0, 0.0]).collect();
/// let scan = LabelledScan {
///     labels: vec![Label::new(10, 1); xyz.len()],
///     scan: Scan { remission: vec![0.0; xyz.len()], xyz },
///     dropped_non_finite: 0,
/// };
/// let graph = build_graph(&scan, &GraphConfig::default(), None);
/// assert_eq!(graph.nodes.len(), 1);
/// assert!((graph.nodes[0].centroid.x - 1.45).abs() < 1e-5);
/// ```
pub fn build_graph(scan: &LabelledScan, config: &GraphConfig, pose: Option<Iso3>) -> SemanticGraph {
    let map = &config.class_map;
    let xyz = &scan.scan.xyz;
    let mut by_class: Vec<Vec<u32>> = vec![Vec::new(); map.node_classes().len()];
    for (i, label) in scan.labels.iter().enumerate().take(xyz.len()) {
        if !is_finite_point(&xyz[i]) {
            continue;
        }
        if let Some(c) = map.node_class(label.semantic()) {
            by_class[usize::from(c)].push(i as u32);
        }
    }

    let mut groups: Vec<(u8, Vec<u32>)> = Vec::new();
    for (class, indices) in by_class.into_iter().enumerate() {
        let spec = &map.node_classes()[class];
        let mut instances: BTreeMap<u16, Vec<u32>> = BTreeMap::new();
        let mut unassigned = Vec::new();
        for i in indices {
            let instance = scan.labels[i as usize].instance();
            if spec.segmentation == Segmentation::InstancesThenClusters && instance != 0 {
                instances.entry(instance).or_default().push(i);
            } else {
                unassigned.push(i);
            }
        }
        let class = class as u8;
        groups.extend(
            instances
                .into_values()
                .filter(|g| g.len() >= map.instance_min_points())
                .map(|g| (class, g)),
        );
        let points: Vec<[f32; 3]> = unassigned.iter().map(|&i| xyz[i as usize]).collect();
        for cluster in euclidean_clusters(&points, &spec.cluster) {
            groups.push((
                class,
                cluster
                    .into_iter()
                    .map(|k| unassigned[k as usize])
                    .collect(),
            ));
        }
    }

    let point_sets: Vec<Vec<[f32; 3]>> = groups
        .iter()
        .map(|(_, g)| g.iter().map(|&i| xyz[i as usize]).collect())
        .collect();
    // Each node's mean in double precision: its centroid, and SG_PR's edge midpoints.
    let means: Vec<[f64; 3]> = point_sets.iter().map(|p| mean_f64(p)).collect();
    let nodes: Vec<Node> = groups
        .iter()
        .zip(&point_sets)
        .zip(&means)
        .map(|(((class, _), points), mean)| node_of(*class, points, *mean, config.descriptor))
        .collect();
    let edges = match config.edge_rule {
        EdgeRule::SgPr => midpoint_edges(&nodes, &point_sets, &means, config.edge_distance),
        EdgeRule::ClosestPoints => proximity_edges(&nodes, &point_sets, config.edge_distance),
    };
    SemanticGraph { nodes, edges, pose }
}

/// The node of one group of points, whose mean is `mean`.
fn node_of(class: u8, points: &[[f32; 3]], mean: [f64; 3], descriptor: Descriptor) -> Node {
    let centroid = Point3::new(mean[0] as f32, mean[1] as f32, mean[2] as f32);
    Node {
        class,
        centroid,
        bbox: Aabb::from_points(points.iter().map(glam_vec)),
        point_count: points.len(),
        descriptor: (descriptor == Descriptor::Fpfh)
            .then(|| fpfh_descriptor(points, &centroid).to_vec()),
    }
}

/// Edges by SG_PR's rule: for each pair, the distance between the point of each node nearest
/// the midpoint of their centroids (the first such point in scan order on a tie, as numpy's
/// `argmin`), in double precision (`centroids`: the nodes' means). That distance is at least
/// the boxes' distance, so pairs whose boxes are farther apart are skipped.
fn midpoint_edges(
    nodes: &[Node],
    point_sets: &[Vec<[f32; 3]>],
    centroids: &[[f64; 3]],
    max_distance: f32,
) -> Vec<Edge> {
    let max = f64::from(max_distance);
    let mut edges = Vec::new();
    for a in 0..nodes.len() {
        for b in a + 1..nodes.len() {
            if f64::from(aabb_distance_sq(&nodes[a].bbox, &nodes[b].bbox)) > max * max {
                continue;
            }
            let mid: [f64; 3] = std::array::from_fn(|k| (centroids[a][k] + centroids[b][k]) / 2.0);
            let (pa, pb) = (
                nearest_to(&point_sets[a], mid),
                nearest_to(&point_sets[b], mid),
            );
            let d = (0..3).map(|k| (pa[k] - pb[k]).powi(2)).sum::<f64>().sqrt();
            if d <= max {
                edges.push(Edge {
                    from: a as u32,
                    to: b as u32,
                    weight: (1.0 - d / max) as f32,
                });
            }
        }
    }
    edges
}

/// The mean of `points` in double precision.
fn mean_f64(points: &[[f32; 3]]) -> [f64; 3] {
    let mut sum = [0f64; 3];
    for p in points {
        for k in 0..3 {
            sum[k] += f64::from(p[k]);
        }
    }
    sum.map(|s| s / points.len().max(1) as f64)
}

/// The first of `points` nearest `target`, in double precision.
fn nearest_to(points: &[[f32; 3]], target: [f64; 3]) -> [f64; 3] {
    let mut best = (f64::INFINITY, [0f64; 3]);
    for p in points {
        let p = p.map(f64::from);
        let d = (0..3).map(|k| (p[k] - target[k]).powi(2)).sum::<f64>();
        if d < best.0 {
            best = (d, p);
        }
    }
    best.1
}

/// Side (metres) of the cells that bound node-to-node distances in the edge search.
const EDGE_CELL_SIDE: f32 = 1.0;
/// Nearest cells of each node brute-forced first, for an early upper bound.
const SEED_CELLS: usize = 4;

/// Edges between nodes whose closest points are within `max_distance` ([`EdgeRule::ClosestPoints`]).
fn proximity_edges(nodes: &[Node], point_sets: &[Vec<[f32; 3]>], max_distance: f32) -> Vec<Edge> {
    let max_sq = max_distance * max_distance;
    let cells: Vec<Cells> = point_sets
        .iter()
        .map(|p| Cells::new(p, EDGE_CELL_SIDE, 0))
        .collect();
    let mut edges = Vec::new();
    for a in 0..nodes.len() {
        for b in a + 1..nodes.len() {
            if aabb_distance_sq(&nodes[a].bbox, &nodes[b].bbox) > max_sq {
                continue;
            }
            let best = closest_distance_sq(
                (&cells[a], &nodes[a].bbox),
                (&cells[b], &nodes[b].bbox),
                max_sq,
            );
            if best <= max_sq {
                let weight = 1.0 - best.sqrt() / max_distance;
                edges.push(Edge {
                    from: a as u32,
                    to: b as u32,
                    weight,
                });
            }
        }
    }
    edges
}

/// The smallest squared distance between the points of two cell sets (each with the box of
/// all its points) when it is at most `limit_sq`; otherwise some value above `limit_sq`.
///
/// Exact branch and bound: the nearest few cells of each side give an upper bound, then only
/// cell pairs whose boxes are closer than the best distance so far are compared point by point,
/// nearest first.
fn closest_distance_sq(a: (&Cells, &Aabb), b: (&Cells, &Aabb), limit_sq: f32) -> f32 {
    // Cells of one side within the limit of the other side's box, the nearest few first.
    let near = |cells: &Cells, other: &Aabb| {
        let mut near: Vec<(f32, usize)> = (cells.cells.iter().enumerate())
            .map(|(i, c)| (aabb_distance_sq(&c.bounds, other), i))
            .filter(|&(d, _)| d <= limit_sq)
            .collect();
        if near.len() > SEED_CELLS {
            near.select_nth_unstable_by(SEED_CELLS - 1, |x, y| x.0.total_cmp(&y.0));
        }
        near
    };
    let (mut near_a, mut near_b) = (near(a.0, b.1), near(b.0, a.1));
    let cell_pair = |i: usize, j: usize, best: f32| {
        let (ca, cb) = (&a.0.cells[i], &b.0.cells[j]);
        if ca.end - ca.start <= cb.end - cb.start {
            closest_to_cell(a.0, ca, b.0, cb, best)
        } else {
            closest_to_cell(b.0, cb, a.0, ca, best)
        }
    };
    let mut best = f32::INFINITY;
    for &(_, i) in near_a.iter().take(SEED_CELLS) {
        for &(_, j) in near_b.iter().take(SEED_CELLS) {
            best = cell_pair(i, j, best);
        }
    }
    // Only cells within the bound so far of the other side's box can hold a closer pair.
    for near in [&mut near_a, &mut near_b] {
        near.retain(|&(d, _)| d <= best.min(limit_sq));
        near.sort_unstable_by(|x, y| x.0.total_cmp(&y.0));
    }
    let mut candidates: Vec<(f32, usize, usize)> = Vec::new();
    for &(da, i) in &near_a {
        if da > best.min(limit_sq) {
            break;
        }
        for &(db, j) in &near_b {
            if db > best.min(limit_sq) {
                break;
            }
            let d = aabb_distance_sq(&a.0.cells[i].bounds, &b.0.cells[j].bounds);
            if d < best.min(limit_sq) {
                candidates.push((d, i, j));
            }
        }
    }
    // The closest few pairs of boxes first (a selection), so that sorting sees only the pairs
    // that the bound then leaves.
    let by_distance = |x: &(f32, usize, usize), y: &(f32, usize, usize)| x.0.total_cmp(&y.0);
    let seeds = SEED_CELLS.min(candidates.len());
    if candidates.len() > seeds {
        candidates.select_nth_unstable_by(seeds, by_distance);
    }
    for &(d, i, j) in &candidates[..seeds] {
        if d < best {
            best = cell_pair(i, j, best);
        }
    }
    let mut rest: Vec<(f32, usize, usize)> = candidates[seeds..]
        .iter()
        .copied()
        .filter(|&(d, _, _)| d < best)
        .collect();
    rest.sort_unstable_by(by_distance);
    for (d, i, j) in rest {
        if d >= best {
            break;
        }
        best = cell_pair(i, j, best);
    }
    best
}

/// `best` lowered to the smallest squared distance between the points of cell `ca` of `a`
/// and cell `cb` of `b`, if that is smaller: every point of `ca` that its distance to the box
/// of `cb` does not rule out is compared with all points of `cb`.
fn closest_to_cell(a: &Cells, ca: &Cell, b: &Cells, cb: &Cell, mut best: f32) -> f32 {
    for k in ca.start..ca.end {
        let p = a.point(k);
        if point_aabb_distance_sq(&p, &cb.bounds) < best {
            best = best.min(b.nearest_sq(p, cb, 0.0));
        }
    }
    best
}
