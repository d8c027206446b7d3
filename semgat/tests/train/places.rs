//! Seeded synthetic places and scans of them: a place is a layout of object nodes, whose
//! classes lean towards three classes of its own; a scan of it sees each node with
//! probability 0.8, moved by up to 0.3 m. Two scans of one place are a revisit, scans of two
//! places are not.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use semgat::training::{GraphPair, GraphPairs};
use semgraph::{Node, SemanticGraph};

/// `count` places of `nodes` nodes each.
pub fn places(count: usize, nodes: usize, seed: u64) -> Vec<Vec<Node>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..count)
        .map(|_| {
            let own: [u8; 3] = [(); 3].map(|_| rng.random_range(0..12));
            (0..nodes)
                .map(|_| {
                    let class = if rng.random_bool(0.7) {
                        own[rng.random_range(0..3)]
                    } else {
                        rng.random_range(0..12)
                    };
                    let c = [(); 3].map(|_| rng.random_range(-25.0f32..25.0));
                    let h = [(); 3].map(|_| rng.random_range(0.3f32..2.0));
                    node(class, c, h)
                })
                .collect()
        })
        .collect()
}

/// A node of `class` centred at `c` with half-sizes `h`.
pub fn node(class: u8, c: [f32; 3], h: [f32; 3]) -> Node {
    Node::centred_box(class, c, h, 100)
}

/// One scan of `place`.
pub fn scan(place: &[Node], rng: &mut impl Rng) -> SemanticGraph {
    let mut nodes = Vec::new();
    for n in place {
        if !rng.random_bool(0.8) {
            continue;
        }
        let t = [(); 3].map(|_| rng.random_range(-0.3f32..0.3));
        let mut c = n.bbox_channels();
        for axis in 0..3 {
            c[2 * axis] += t[axis];
            c[2 * axis + 1] += t[axis];
        }
        nodes.push(Node {
            centroid: n.centroid + semgraph::math::Vector3::new(t[0], t[1], t[2]),
            bbox: Node::bbox_from_channels(c),
            ..n.clone()
        });
    }
    SemanticGraph {
        nodes,
        ..Default::default()
    }
}

/// `count` pairs over `places`, alternating revisits (two scans of one place) and
/// non-revisits (scans of two places), each scan a graph of its own.
pub fn pairs(places: &[Vec<Node>], count: usize, seed: u64) -> GraphPairs {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut set = GraphPairs::new();
    for k in 0..count {
        let a = rng.random_range(0..places.len());
        let positive = k % 2 == 0;
        let b = if positive {
            a
        } else {
            (a + rng.random_range(1..places.len())) % places.len()
        };
        let first = set.push_graph(scan(&places[a], &mut rng));
        let second = set.push_graph(scan(&places[b], &mut rng));
        set.push_pair(GraphPair {
            first,
            second,
            positive,
        })
        .expect("both graphs were just added");
    }
    set
}

/// Max F1 over all thresholds, pairs of equal score entering together (the test's own
/// oracle, independent of the crates under test).
pub fn max_f1(scores: &[f64], labels: &[bool]) -> f64 {
    let mut order: Vec<usize> = (0..scores.len()).collect();
    order.sort_by(|&a, &b| scores[b].total_cmp(&scores[a]));
    let positives = labels.iter().filter(|l| **l).count() as f64;
    let (mut tp, mut predicted, mut best) = (0.0, 0.0, 0.0f64);
    for (k, &i) in order.iter().enumerate() {
        tp += f64::from(u8::from(labels[i]));
        predicted += 1.0;
        let tie_follows = order.get(k + 1).is_some_and(|&j| scores[j] == scores[i]);
        if !tie_follows && tp > 0.0 {
            let (p, r) = (tp / predicted, tp / positives);
            best = best.max(2.0 * p * r / (p + r));
        }
    }
    best
}

/// The max F1 of a constant score on `labels`: every pair predicted a revisit.
pub fn chance_max_f1(labels: &[bool]) -> f64 {
    max_f1(&vec![0.5; labels.len()], labels)
}

#[test]
fn the_oracle_scores_ties_together() {
    let _autodiff = crate::common::autodiff_lock();
    // Threshold 0.8 admits both 0.8s: P = 2/3, R = 1, F1 = 0.8; 0.9 alone: P = 1, R = 1/2.
    let labels = [true, false, true, false];
    assert!((max_f1(&[0.9, 0.8, 0.8, 0.1], &labels) - 0.8).abs() < 1e-12);
    assert!((chance_max_f1(&labels) - 2.0 / 3.0).abs() < 1e-12);
}
