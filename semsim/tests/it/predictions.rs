//! Predicted labels reach about the mIoU of RangeNet++ (52% on SemanticKITTI).

use crate::{Simulation, coarse_lidar, sequence_00};
use semgraph::ClassMap;
use semsim::{PredictionConfig, predict_labels};

/// Mean IoU over the learning classes present in the ground truth.
fn miou(truth: &[u8], predicted: &[u8], classes: usize) -> f64 {
    let mut inter = vec![0usize; classes];
    let mut union = vec![0usize; classes];
    let mut present = vec![false; classes];
    for (&t, &p) in truth.iter().zip(predicted) {
        present[usize::from(t)] = true;
        if t == p {
            inter[usize::from(t)] += 1;
            union[usize::from(t)] += 1;
        } else {
            union[usize::from(t)] += 1;
            union[usize::from(p)] += 1;
        }
    }
    let ious: Vec<f64> = (1..classes)
        .filter(|&c| present[c])
        .map(|c| inter[c] as f64 / union[c] as f64)
        .collect();
    ious.iter().sum::<f64>() / ious.len() as f64
}

#[test]
fn predicted_labels_have_about_half_miou() {
    let trajectory = sequence_00();
    let simulation = Simulation::new(&trajectory, coarse_lidar());
    let map = ClassMap::semantic_kitti();
    let (mut truth, mut predicted) = (Vec::new(), Vec::new());
    for (k, frame) in [0usize, 600, 1200, 1800].into_iter().enumerate() {
        let sim = simulation.scan(frame);
        let config = PredictionConfig {
            seed: k as u64,
            ..Default::default()
        };
        let pred = predict_labels(&sim.scan.xyz, &sim.labels, &config);
        truth.extend(sim.labels.iter().map(|l| map.learning_class(l.semantic())));
        predicted.extend(pred.iter().map(|l| map.learning_class(l.semantic())));
    }
    let m = miou(&truth, &predicted, map.learning_classes().len());
    eprintln!("predicted-label mIoU: {m:.3}");
    assert!((0.4..0.65).contains(&m), "mIoU {m}");
    // The ground truth against itself is perfect, so the measure is sound.
    assert!((miou(&truth, &truth, 20) - 1.0).abs() < 1e-12);
}
