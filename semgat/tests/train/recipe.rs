//! The recipe's draws: nodes are subsampled anew at every draw and augmented; every model of
//! the paper's tables (its model, SGPR, an ablation read from JSON, the FPFH variant, another
//! node count) trains through the one `train`.

use crate::common::{Train, small_model, small_model_with, weights};
use crate::places::{node, pairs, places};
use semgat::training::{GraphPair, GraphPairs, Run, TrainingConfig, draw_pair, train};
use semgat::{ComparatorConfig, EncoderConfig, Geometry, ModelConfig};
use semgraph::SemanticGraph;

/// One pair of a 30-node graph with itself.
fn big_pair() -> GraphPairs {
    let nodes = (0..30)
        .map(|i| node((i % 12) as u8, [i as f32, 0.5 * i as f32, 1.0], [0.5; 3]))
        .collect();
    let mut set = GraphPairs::new();
    let g = set.push_graph(SemanticGraph {
        nodes,
        ..Default::default()
    });
    set.push_pair(GraphPair {
        first: g,
        second: g,
        positive: true,
    })
    .unwrap();
    set
}

#[test]
fn nodes_are_subsampled_anew_at_every_draw() {
    let _autodiff = crate::common::autodiff_lock();
    let set = big_pair();
    let encoder = small_model().encoder; // 12 of the 30 nodes
    let (a, b) = draw_pair(&set, 0, &encoder, 3, 0, false);
    assert_eq!(
        draw_pair(&set, 0, &encoder, 3, 0, false),
        (a.clone(), b.clone())
    );
    assert_ne!(a, b, "the two sides are drawn independently");
    let (next_epoch, _) = draw_pair(&set, 0, &encoder, 3, 1, false);
    assert_ne!(a, next_epoch, "another epoch draws other nodes");
    // Without augmentation the kept nodes are graph nodes in ascending order: x = index.
    let xs = &a.centroid[0..12];
    assert!(xs.windows(2).all(|w| w[0] < w[1]) && xs.iter().all(|x| x.fract() == 0.0));
    assert_eq!(a.valid, 12);
}

#[test]
fn drawn_pairs_are_augmented_in_geometry_only() {
    let _autodiff = crate::common::autodiff_lock();
    let set = big_pair();
    let encoder = small_model().encoder;
    let (plain, _) = draw_pair(&set, 0, &encoder, 3, 0, false);
    let (augmented, _) = draw_pair(&set, 0, &encoder, 3, 0, true);
    assert_eq!(
        plain.one_hot, augmented.one_hot,
        "same nodes, classes untouched"
    );
    assert_ne!(plain.centroid, augmented.centroid);
    assert_ne!(plain.bbox, augmented.bbox);
    // Rigid parts and a scale of at most 1.25 (plus jitter and shift) keep the spread of the
    // centroids within bounds.
    let spread = |rows: &[f32]| {
        let x = &rows[0..12];
        x.iter().cloned().fold(f32::MIN, f32::max) - x.iter().cloned().fold(f32::MAX, f32::min)
    };
    let extent = |i: &semgraph::ModelInput| {
        (0..3)
            .map(|axis| spread(&i.centroid[axis * 12..]))
            .fold(0.0f32, f32::max)
    };
    assert!(extent(&augmented) < 1.25 * 1.2 * 29.0 * 1.2 + 2.0);
}

fn trains_one_epoch(model: &ModelConfig, set: &GraphPairs) {
    let settings = TrainingConfig::new()
        .with_epochs(1)
        .with_batch_size(8)
        .with_learning_rate(1e-3);
    let device = Default::default();
    let init = model.init::<Train>(&device);
    let trained = train::<Train>(&Run::new(model, &settings, set), &device, &mut |_| {}).unwrap();
    assert!(trained.history.final_loss().is_finite());
    assert_ne!(weights(&init), weights(&trained.model), "the weights moved");
}

#[test]
fn every_model_of_the_tables_trains_through_one_path() {
    let _autodiff = crate::common::autodiff_lock();
    let world = places(6, 24, 4);
    let set = pairs(&world, 8, 5);
    trains_one_epoch(&small_model(), &set);
    // SGPR as published (100 nodes, EdgeConv, conv fusion, SimGNN).
    trains_one_epoch(&ModelConfig::sgpr(), &set);
    // An ablation row as a user names it: a ModelConfig JSON (no geometry branch, conv
    // fusion).
    let mut json: serde_json::Value = serde_json::from_str(&small_model().to_string()).unwrap();
    json["encoder"]["geometry"] = serde_json::Value::Null;
    json["encoder"]["fusion"] = "Conv".into();
    let ablation: ModelConfig = serde_json::from_value(json).unwrap();
    assert_eq!(ablation.encoder.geometry, None);
    trains_one_epoch(&ablation, &set);
    // Another node count.
    trains_one_epoch(
        &ModelConfig::new(
            EncoderConfig::paper().with_node_num(10).with_k(5),
            ComparatorConfig::paper(),
        ),
        &set,
    );
    // The FPFH variant, on graphs with descriptors.
    let mut with_fpfh = GraphPairs::new();
    for g in set.graphs() {
        let mut g = g.clone();
        for (i, n) in g.nodes.iter_mut().enumerate() {
            n.descriptor = Some((0..33).map(|k| ((i + k) % 7) as f32).collect());
        }
        with_fpfh.push_graph(g);
    }
    for p in set.pairs() {
        with_fpfh.push_pair(*p).unwrap();
    }
    let fpfh = small_model_with(|e| e.with_geometry(Some(Geometry::Fpfh)));
    trains_one_epoch(&fpfh, &with_fpfh);
}
