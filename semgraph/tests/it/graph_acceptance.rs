//! A labelled scan built here, with instances and clusters of known classes, ids and
//! positions, must give exactly the expected nodes, classes, centroids and boxes.

use semgraph::{EdgeRule, GraphConfig, Label, LabelledScan, Scan, build_graph};

/// Accumulates points and the expected node of each group.
#[derive(Default)]
struct SceneBuilder {
    scan: LabelledScan,
    expected: Vec<(u8, Vec<[f32; 3]>)>,
}

impl SceneBuilder {
    /// Adds points with a label; `node` is the node class they must form (None: no node).
    fn add(&mut self, points: Vec<[f32; 3]>, semantic: u16, instance: u16, node: Option<u8>) {
        for p in &points {
            self.scan.scan.xyz.push(*p);
            self.scan.scan.remission.push(0.5);
            self.scan.labels.push(Label::new(semantic, instance));
        }
        if let Some(class) = node {
            self.expected.push((class, points));
        }
    }
}

/// `n` points on a regular grid in the box `lo..hi` (spacing chosen to fill it).
fn grid(lo: [f32; 3], hi: [f32; 3], n: [usize; 3]) -> Vec<[f32; 3]> {
    let step = |k: usize| {
        if n[k] > 1 {
            (hi[k] - lo[k]) / (n[k] - 1) as f32
        } else {
            0.0
        }
    };
    let mut out = Vec::new();
    for i in 0..n[0] {
        for j in 0..n[1] {
            for k in 0..n[2] {
                out.push([
                    lo[0] + step(0) * i as f32,
                    lo[1] + step(1) * j as f32,
                    lo[2] + step(2) * k as f32,
                ]);
            }
        }
    }
    out
}

/// A vertical pole of `n` points at (x, y), 5 cm apart.
fn pole(x: f32, y: f32, n: usize) -> Vec<[f32; 3]> {
    (0..n).map(|i| [x, y, -1.7 + 0.05 * i as f32]).collect()
}

#[test]
fn graph_has_exactly_the_expected_nodes() {
    let mut s = SceneBuilder::default();
    // Road, person and parking points never become nodes.
    s.add(
        grid([-20.0, -4.0, -1.75], [20.0, 4.0, -1.75], [80, 16, 1]),
        40,
        0,
        None,
    );
    s.add(
        grid([3.0, 3.0, -1.7], [3.4, 3.4, 0.0], [4, 4, 8]),
        30,
        1,
        None,
    );
    s.add(
        grid([-10.0, 10.0, -1.7], [-5.0, 12.0, -1.7], [10, 5, 1]),
        44,
        0,
        None,
    );
    // Cars (raw 10) by instance id: id 9 first in the scan, id 5 second, id 3 too small (15).
    s.add(
        grid([20.0, -8.0, -1.5], [24.0, -6.0, 0.0], [5, 3, 2]),
        10,
        9,
        Some(0),
    );
    s.add(
        grid([10.0, 2.0, -1.0], [12.0, 3.0, 0.5], [5, 5, 2]),
        10,
        5,
        Some(0),
    );
    s.add(
        grid([-15.0, -8.0, -1.0], [-14.0, -7.0, 0.0], [5, 3, 1]),
        10,
        3,
        None,
    );
    // A building wall (raw 50): one cluster of 600 points (2 m tolerance, min 300).
    s.add(
        grid([-30.0, 15.0, -1.5], [-15.5, 15.0, 8.0], [30, 1, 20]),
        50,
        0,
        Some(5),
    );
    // Two vegetation blobs (raw 70) 30 m apart: two clusters of 250 (min 200).
    s.add(
        grid([30.0, 10.0, -1.0], [31.5, 12.1, 0.2], [5, 10, 5]),
        70,
        0,
        Some(7),
    );
    s.add(
        grid([30.0, -20.0, -1.0], [31.5, -17.9, 0.2], [5, 10, 5]),
        70,
        0,
        Some(7),
    );
    // Poles (raw 80, 0.2 m tolerance, min 100): two kept 3 m apart, one of 60 points dropped.
    s.add(pole(5.0, 5.0, 120), 80, 0, Some(10));
    s.add(pole(5.0, 8.0, 120), 80, 0, Some(10));
    s.add(pole(-5.0, 8.0, 60), 80, 0, None);

    // The builder orders nodes by class; within a class, instances by id, then clusters in
    // scan order. Reorder the expectation the same way (car id 5 before id 9).
    s.expected.swap(0, 1);
    let graph = build_graph(&s.scan, &GraphConfig::default(), None);
    assert_eq!(
        graph.nodes.len(),
        s.expected.len(),
        "nodes: {:?}",
        graph.nodes.iter().map(|n| n.class).collect::<Vec<_>>()
    );
    for (node, (class, points)) in graph.nodes.iter().zip(&s.expected) {
        assert_eq!(node.class, *class);
        assert_eq!(node.point_count, points.len());
        for k in 0..3 {
            let mean = points.iter().map(|p| f64::from(p[k])).sum::<f64>() / points.len() as f64;
            assert!(
                (f64::from(node.centroid[k]) - mean).abs() < 1e-4,
                "class {class} axis {k}"
            );
        }
        let lo = [0, 1, 2].map(|k| points.iter().map(|p| p[k]).fold(f32::INFINITY, f32::min));
        let hi = [0, 1, 2].map(|k| {
            points
                .iter()
                .map(|p| p[k])
                .fold(f32::NEG_INFINITY, f32::max)
        });
        assert_eq!(
            node.bbox_channels(),
            [lo[0], hi[0], lo[1], hi[1], lo[2], hi[2]]
        );
    }
    // The two kept poles are 3 m apart: one edge of weight 1 - 3/5.
    let (p1, p2) = (graph.nodes.len() as u32 - 2, graph.nodes.len() as u32 - 1);
    let edge = graph
        .edges
        .iter()
        .find(|e| (e.from, e.to) == (p1, p2))
        .expect("pole edge");
    assert!((edge.weight - 0.4).abs() < 1e-5, "{edge:?}");
    // The vegetation blobs are 28 m apart: no edge.
    assert!(!graph.edges.iter().any(|e| (e.from, e.to) == (3, 4)));
}

#[test]
fn empty_scan_gives_an_empty_graph() {
    let graph = build_graph(&LabelledScan::default(), &GraphConfig::default(), None);
    assert!(graph.is_empty() && graph.edges.is_empty());
    let only_road = LabelledScan {
        scan: Scan {
            xyz: vec![[1.0, 0.0, -1.7]; 500],
            remission: vec![0.1; 500],
        },
        labels: vec![Label::new(40, 0); 500],
        dropped_non_finite: 0,
    };
    assert!(build_graph(&only_road, &GraphConfig::default(), None).is_empty());
}

/// The distance between the points of `a` and `b` nearest the midpoint of their means (SG_PR's
/// edge rule), in double precision.
fn midpoint_distance(a: &[[f32; 3]], b: &[[f32; 3]]) -> f64 {
    let mean = |g: &[[f32; 3]]| {
        [0, 1, 2].map(|k| g.iter().map(|p| f64::from(p[k])).sum::<f64>() / g.len() as f64)
    };
    let (ma, mb) = (mean(a), mean(b));
    let mid = [0, 1, 2].map(|k| (ma[k] + mb[k]) / 2.0);
    let dist = |p: [f64; 3], q: [f64; 3]| (0..3).map(|k| (p[k] - q[k]).powi(2)).sum::<f64>().sqrt();
    let nearest = |g: &[[f32; 3]]| {
        g.iter()
            .map(|p| p.map(f64::from))
            .min_by(|p, q| dist(*p, mid).total_cmp(&dist(*q, mid)))
            .unwrap()
    };
    dist(nearest(a), nearest(b))
}

#[test]
fn edges_match_brute_force_distances_under_both_rules() {
    // Random blobs of several classes; under each rule every edge's weight must equal
    // 1 - d/5 with d the brute-force distance, and every pair within 5 m must have an edge.
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
    let mut scan = LabelledScan::default();
    let mut groups: Vec<Vec<[f32; 3]>> = Vec::new();
    for id in 1..=12u16 {
        let c = [
            rng.random_range(-15.0..15.0),
            rng.random_range(-15.0..15.0),
            0.0f32,
        ];
        let pts: Vec<[f32; 3]> = (0..rng.random_range(30..300))
            .map(|_| {
                [
                    c[0] + rng.random_range(-2.0..2.0),
                    c[1] + rng.random_range(-2.0..2.0),
                    rng.random_range(-1.0..1.0),
                ]
            })
            .collect();
        for p in &pts {
            scan.scan.xyz.push(*p);
            scan.scan.remission.push(0.0);
            scan.labels.push(Label::new(10, id));
        }
        groups.push(pts);
    }
    let closest = |a: &[[f32; 3]], b: &[[f32; 3]]| {
        a.iter()
            .flat_map(|p| {
                b.iter().map(move |q| {
                    ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt()
                })
            })
            .fold(f32::INFINITY, f32::min)
    };
    let mut edges = Vec::new();
    for rule in [EdgeRule::ClosestPoints, EdgeRule::SgPr] {
        let config = GraphConfig {
            edge_rule: rule,
            ..GraphConfig::default()
        };
        let graph = build_graph(&scan, &config, None);
        assert_eq!(graph.nodes.len(), 12);
        for a in 0..12 {
            for b in a + 1..12 {
                let d = match rule {
                    EdgeRule::ClosestPoints => closest(&groups[a], &groups[b]),
                    EdgeRule::SgPr => midpoint_distance(&groups[a], &groups[b]) as f32,
                };
                let edge = graph
                    .edges
                    .iter()
                    .find(|e| (e.from, e.to) == (a as u32, b as u32));
                match edge {
                    Some(e) => assert!(
                        (e.weight - (1.0 - d / 5.0)).abs() < 1e-5,
                        "{rule:?} {a}-{b}: {e:?} vs d={d}"
                    ),
                    None => assert!(d > 5.0, "{rule:?} {a}-{b} at {d} m has no edge"),
                }
            }
        }
        edges.push(graph.edges.iter().map(|e| e.weight).sum::<f32>());
    }
    // The midpoint rule's distance is never below the closest points': lighter edges, and
    // here strictly lighter (the test would not tell the rules apart otherwise).
    assert!(edges[1] < edges[0], "total edge weights {edges:?}");
}
