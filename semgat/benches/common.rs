//! Seeded random inputs shared by the benches.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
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
