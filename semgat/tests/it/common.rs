//! Shared helpers: where `../shared` is, and the reference files.

use std::path::PathBuf;

/// The shared data folder (`SEMLOOP_SHARED`, else `<workspace>/../shared`), when present.
pub fn shared() -> Option<PathBuf> {
    semgraph::shared::shared_path_or_skip("reference").map(|r| r.join(".."))
}

/// A file under `shared/reference/`, when the shared folder is present.
pub fn reference(rel: &str) -> Option<PathBuf> {
    shared().map(|s| s.join("reference").join(rel))
}

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use semgraph::ModelInput;

/// A random graph of `valid` nodes in `node_num` columns (12 classes), with a 33-value
/// descriptor per node when `fpfh`.
pub fn random_input(rng: &mut ChaCha8Rng, node_num: usize, valid: usize, fpfh: bool) -> ModelInput {
    let n = node_num;
    let mut input = ModelInput {
        node_num: n,
        valid,
        bbox: vec![0.0; 6 * n],
        centroid: vec![0.0; 3 * n],
        one_hot: vec![0.0; 12 * n],
        descriptor: fpfh.then(|| vec![0.0; 33 * n]),
    };
    for col in 0..valid {
        for axis in 0..3 {
            let c: f32 = rng.random_range(-20.0..20.0);
            let half: f32 = rng.random_range(0.2..2.0);
            input.centroid[axis * n + col] = c;
            input.bbox[2 * axis * n + col] = c - half;
            input.bbox[(2 * axis + 1) * n + col] = c + half;
        }
        input.one_hot[rng.random_range(0..12) * n + col] = 1.0;
        if let Some(d) = &mut input.descriptor {
            for row in 0..33 {
                d[row * n + col] = rng.random_range(0.0..1.0);
            }
        }
    }
    input
}

/// A seeded generator.
pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}
