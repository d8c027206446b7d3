//! Parity with the published PyTorch code on the released checkpoints.

use crate::common::reference;
use semgat::inference::{load_checkpoint, read_pairs};
use semgat::{CpuBackend, ModelKind, score_pairs};
use serde_json::Value;

struct Reference {
    scores: Vec<f64>,
    vectors: Vec<(Vec<f64>, Vec<f64>)>,
    kinds: Vec<String>,
}

fn read_reference(path: &std::path::Path) -> Reference {
    let v: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let pairs = v["pairs"].as_array().unwrap();
    let nums = |x: &Value| -> Vec<f64> {
        x.as_array()
            .map(|a| a.iter().map(|v| v.as_f64().unwrap()).collect())
            .unwrap_or_default()
    };
    Reference {
        scores: pairs.iter().map(|p| p["score"].as_f64().unwrap()).collect(),
        vectors: pairs
            .iter()
            .map(|p| (nums(&p["graph_vector_1"]), nums(&p["graph_vector_2"])))
            .collect(),
        kinds: pairs
            .iter()
            .map(|p| p["kind"].as_str().unwrap_or("").to_string())
            .collect(),
    }
}

/// Largest relative error of `got` against `want`, relative to `want`'s norm.
fn relative_error(got: &[f32], want: &[f64]) -> f64 {
    let norm = want.iter().map(|w| w * w).sum::<f64>().sqrt().max(1e-12);
    got.iter()
        .zip(want)
        .map(|(g, w)| (*g as f64 - w).abs() / norm)
        .fold(0.0, f64::max)
}

fn check(kind: ModelKind, checkpoint: &str, vectors: &str) {
    let (Some(ckpt), Some(file)) = (reference(checkpoint), reference(vectors)) else {
        return;
    };
    let device = Default::default();
    let (model, config) = load_checkpoint::<CpuBackend>(kind, &ckpt, &device).unwrap();
    let inputs = read_pairs(&file, &config.encoder.input_config()).unwrap();
    let want = read_reference(&file);
    let got = score_pairs(&model, &config, &inputs, 16, &device).unwrap();
    assert_eq!(got.scores.len(), want.scores.len());
    let mut worst = (0.0f64, 0usize);
    for (i, (g, w)) in got.scores.iter().zip(&want.scores).enumerate() {
        let e = (*g as f64 - w).abs();
        if e > worst.0 {
            worst = (e, i);
        }
    }
    let mut worst_vec = 0.0f64;
    for (i, (w1, w2)) in want.vectors.iter().enumerate() {
        if w1.is_empty() {
            continue;
        }
        worst_vec = worst_vec
            .max(relative_error(&got.graph_vectors_1[i], w1))
            .max(relative_error(&got.graph_vectors_2[i], w2));
    }
    eprintln!(
        "{vectors}: max score error {:.3e} (pair {} {}), max vector relative error {:.3e}",
        worst.0, worst.1, want.kinds[worst.1], worst_vec
    );
    for (i, (g, w)) in got.scores.iter().zip(&want.scores).enumerate() {
        assert!(
            (*g as f64 - w).abs() <= 1e-4,
            "pair {i} ({}): score {g} vs published {w}",
            want.kinds[i]
        );
    }
    assert!(
        worst_vec <= 1e-3,
        "graph vectors off by {worst_vec:.3e} relative"
    );
}

#[test]
fn paper_model_matches_the_published_scores_and_vectors() {
    check(
        ModelKind::Slc,
        "checkpoints/slc_fusion_best.pth",
        "vectors/slc_fusion_pairs.json",
    );
}

#[test]
fn sgpr_matches_the_published_scores_including_the_real_graphs() {
    check(
        ModelKind::Sgpr,
        "checkpoints/sgpr_model.pth",
        "vectors/sgpr_pairs.json",
    );
}
