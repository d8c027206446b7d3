//! Seeded random inputs shared by the benches.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use semgat::training::TrainingPair;
use semgraph::ModelInput;

/// `count` random graphs of `valid` nodes laid out in `node_num` columns (12 classes, boxes
/// around centroids spread over 80 m), reproducible from `seed`.
pub fn random_inputs(count: usize, node_num: usize, valid: usize, seed: u64) -> Vec<ModelInput> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..count)
        .map(|_| {
            let n = node_num;
            let mut input = ModelInput {
                node_num: n,
                valid,
                bbox: vec![0.0; 6 * n],
                centroid: vec![0.0; 3 * n],
                one_hot: vec![0.0; 12 * n],
                descriptor: None,
            };
            for col in 0..valid.min(n) {
                for axis in 0..3 {
                    let c: f32 = rng.random_range(-40.0..40.0);
                    let half: f32 = rng.random_range(0.2..3.0);
                    input.centroid[axis * n + col] = c;
                    input.bbox[(2 * axis) * n + col] = c - half;
                    input.bbox[(2 * axis + 1) * n + col] = c + half;
                }
                input.one_hot[rng.random_range(0..12) * n + col] = 1.0;
            }
            input
        })
        .collect()
}

/// `count` labelled pairs of random graphs: every other pair is a revisit (the first graph
/// with its centroids and boxes moved by up to 0.5 m), the others two unrelated graphs.
#[allow(dead_code)] // Not every bench trains.
pub fn random_pairs(count: usize, node_num: usize, seed: u64) -> Vec<TrainingPair> {
    let graphs = random_inputs(2 * count, node_num, node_num.min(50), seed);
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed);
    graphs
        .chunks_exact(2)
        .enumerate()
        .map(|(i, g)| {
            let positive = i % 2 == 0;
            let second = if positive {
                let mut moved = g[0].clone();
                for v in moved.centroid.iter_mut().chain(moved.bbox.iter_mut()) {
                    *v += rng.random_range(-0.5..0.5);
                }
                moved
            } else {
                g[1].clone()
            };
            TrainingPair {
                first: g[0].clone(),
                second,
                positive,
            }
        })
        .collect()
}
