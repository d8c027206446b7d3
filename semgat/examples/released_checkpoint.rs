//! The paper's released checkpoint on the published pairs: load the PyTorch weights, score
//! pairs of real SemanticKITTI graphs beside the scores the published PyTorch code gave them,
//! then score from cached vectors alone (one query against many stored scans, as a loop
//! detector inside SLAM does).
//!
//! `cargo run -p semgat --example released_checkpoint [slc_fusion_best.pth PAIRS.json]`
//! (default: the shared data's `reference/checkpoints/slc_fusion_best.pth` and
//! `reference/vectors/slc_fusion_pairs.json`; without them it says so and stops).

use semgat::inference::{load_checkpoint, read_pairs};
use semgat::{CpuBackend, ModelKind, score_pairs};
use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<PathBuf> = std::env::args().skip(1).map(PathBuf::from).collect();
    let shared = |file: &str| semgraph::shared::shared_path_or_skip(file);
    let (Some(checkpoint), Some(pairs_file)) = (
        args.first()
            .cloned()
            .or_else(|| shared("reference/checkpoints/slc_fusion_best.pth")),
        args.get(1)
            .cloned()
            .or_else(|| shared("reference/vectors/slc_fusion_pairs.json")),
    ) else {
        println!("no checkpoint or pairs file: pass them, or set SEMLOOP_SHARED");
        return Ok(());
    };
    let device = Default::default();
    let (model, config) = load_checkpoint::<CpuBackend>(ModelKind::Slc, &checkpoint, &device)?;

    // The pairs' graphs laid out as the model's input (50 nodes, bbox + centroid + class).
    let pairs = read_pairs(&pairs_file, &config.encoder.input_config())?;
    let scored = score_pairs(&model, &config, &pairs, 32, &device)?;
    let published: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&pairs_file)?)?;
    let published: Vec<f64> = published["pairs"]
        .as_array()
        .map(|pairs| pairs.iter().filter_map(|p| p["score"].as_f64()).collect())
        .unwrap_or_default();
    for (k, (ours, theirs)) in scored.scores.iter().zip(&published).take(4).enumerate() {
        println!("pair {k}: score {ours:.5} (published PyTorch: {theirs:.5})");
    }
    let worst = scored
        .scores
        .iter()
        .zip(&published)
        .map(|(a, b)| (f64::from(*a) - b).abs())
        .fold(0.0, f64::max);
    println!(
        "{} pairs, largest difference from the published scores {worst:.2e}",
        pairs.len()
    );

    // Each graph is encoded once; comparing stored vectors costs only the comparison head.
    let stored_vectors = scored.graph_vectors_2;
    let host = model.comparator.to_host()?;
    let stored = model.comparator.prepare_host(&stored_vectors, &device)?;
    let queries = model
        .comparator
        .prepare_host(&scored.graph_vectors_1[..1], &device)?;
    let mut all = vec![0f32; stored_vectors.len()];
    host.score_into(&host.query(&queries, 0)?, &stored, &mut all)?;
    let best = all
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(b.1))
        .map(|(j, s)| (j, *s));
    println!(
        "pair 0's first graph against all {} second graphs: best {best:?}, its own pair {:.5}",
        all.len(),
        all[0]
    );
    Ok(())
}
