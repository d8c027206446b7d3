//! The host kernel of cached comparisons against the exact pairwise formula
//! (`Comparator::forward`), on random weights and on the released checkpoints.

use crate::common::{RELEASED, reference};
use burn::prelude::*;
use burn::tensor::Distribution;
use semgat::inference::{load_checkpoint, read_pairs};
use semgat::{Comparator, ComparatorConfig, CpuBackend, score_pairs};
use serde_json::Value;

/// The bound on |cached - exact| in score that this file checks (see BENCHMARKS.md).
const SCORE_BOUND: f64 = 2e-5;

/// Largest |cached - oracle| and |forward - oracle| over all pairs of `a` x `b`, the oracle
/// being the unexpanded formula in `f64`.
fn worst_error(comparator: &Comparator<CpuBackend>, a: &[Vec<f32>], b: &[Vec<f32>]) -> (f64, f64) {
    let device = Default::default();
    let ha = comparator.prepare_host(a, &device).unwrap();
    let hb = comparator.prepare_host(b, &device).unwrap();
    let host = comparator.to_host().unwrap();
    let cached = host.score_matrix(&ha, &hb).unwrap();
    assert_eq!(cached.len(), a.len() * b.len());
    let weights = Weights::of(comparator);
    let mut worst = (0f64, 0f64);
    for (i, row) in cached.chunks_exact(b.len()).enumerate() {
        let forward = comparator
            .compare(&vec![a[i].clone(); b.len()], b, &device)
            .unwrap();
        for ((c, f), bj) in row.iter().zip(&forward).zip(b) {
            assert!(c.is_finite() && (0.0..=1.0).contains(c), "score {c}");
            let oracle = weights.exact_f64(&a[i], bj);
            worst.0 = worst.0.max((f64::from(*c) - oracle).abs());
            worst.1 = worst.1.max((f64::from(*f) - oracle).abs());
        }
    }
    worst
}

/// The comparator's weights as `f64`, for [`exact_f64`].
struct Weights {
    w: Vec<f64>,
    block: Vec<f64>,
    bias: Vec<f64>,
    diff: Option<Vec<f64>>,
    fc1: (Vec<f64>, Vec<f64>),
    fc2: (Vec<f64>, f64),
    sizes: [usize; 3],
}

fn f64s<const D: usize>(t: Tensor<CpuBackend, D>) -> Vec<f64> {
    t.into_data()
        .to_vec::<f32>()
        .unwrap()
        .into_iter()
        .map(f64::from)
        .collect()
}

impl Weights {
    fn of(c: &Comparator<CpuBackend>) -> Self {
        let [v, _, s] = c.weight_matrix.dims();
        let h = c.fully_connected_first.weight.dims()[1];
        Weights {
            w: f64s(c.weight_matrix.val()),
            block: f64s(c.weight_matrix_block.val()),
            bias: f64s(c.bias.val()),
            diff: c.difference_matrix.as_ref().map(|d| f64s(d.val())),
            fc1: (
                f64s(c.fully_connected_first.weight.val()),
                f64s(c.fully_connected_first.bias.as_ref().unwrap().val()),
            ),
            fc2: (
                f64s(c.scoring_layer.weight.val()),
                f64s(c.scoring_layer.bias.as_ref().unwrap().val())[0],
            ),
            sizes: [v, s, h],
        }
    }

    /// The released formula in `f64`, unexpanded: the oracle.
    fn exact_f64(&self, e1: &[f32], e2: &[f32]) -> f64 {
        let [v, s, h] = self.sizes;
        let (e1, e2): (Vec<f64>, Vec<f64>) = (
            e1.iter().map(|&x| f64::from(x)).collect(),
            e2.iter().map(|&x| f64::from(x)).collect(),
        );
        let d: Vec<f64> = e1.iter().zip(&e2).map(|(a, b)| a - b).collect();
        let (x1, x2) = if self.diff.is_some() {
            (&d, &d)
        } else {
            (&e1, &e2)
        };
        let z: Vec<f64> = (0..s)
            .map(|k| {
                let mut z = self.bias[k];
                for i in 0..v {
                    for (j, x2j) in x2.iter().enumerate().take(v) {
                        z += x1[i] * self.w[(i * v + j) * s + k] * x2j;
                    }
                    z += self.block[k * 2 * v + i] * e1[i] + self.block[k * 2 * v + v + i] * e2[i];
                    if let Some(wd) = &self.diff {
                        z += wd[k * v + i] * d[i].abs();
                    }
                }
                z.max(0.0)
            })
            .collect();
        let mut logit = self.fc2.1;
        for t in 0..h {
            let mut y = self.fc1.1[t];
            for (k, zk) in z.iter().enumerate() {
                y += self.fc1.0[k * h + t] * zk;
            }
            logit += self.fc2.0[t] * y.max(0.0);
        }
        1.0 / (1.0 + (-logit).exp())
    }
}

/// The score the published code gave each pair of a reference file.
fn published_scores(path: &std::path::Path) -> Vec<f64> {
    let v: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let pairs = v["pairs"].as_array().unwrap();
    pairs.iter().map(|p| p["score"].as_f64().unwrap()).collect()
}

pub fn random_vectors(n: usize, v: usize, std: f64) -> Vec<Vec<f32>> {
    let device = Default::default();
    let t = Tensor::<CpuBackend, 2>::random([n, v], Distribution::Normal(0.0, std), &device);
    let flat: Vec<f32> = t.into_data().to_vec().unwrap();
    flat.chunks(v).map(<[f32]>::to_vec).collect()
}

#[test]
fn host_kernel_matches_the_exact_formula_on_random_weights() {
    let device = Default::default();
    <CpuBackend as burn::tensor::backend::Backend>::seed(&device, 11);
    // The paper's and SGPR's sizes, and sizes that are not whole lanes (padding of the slices,
    // the hidden units and the last block of 8 vectors).
    for (v, s, h) in [(32, 16, 16), (20, 12, 10), (7, 3, 9)] {
        for diff in [true, false] {
            let comparator = ComparatorConfig::new()
                .with_vector_size(v)
                .with_tensor_neurons(s)
                .with_bottleneck(h)
                .with_diff(diff)
                .init::<CpuBackend>(&device);
            // Graph vectors of the released model have norms of about 40 (32 values).
            let a = random_vectors(6, v, 7.0);
            let b = random_vectors(53, v, 7.0); // 7 blocks of 8: a pair pass, a lone one
            let (cached, forward) = worst_error(&comparator, &a, &b);
            eprintln!(
                "random weights v={v} s={s} h={h} diff={diff}: max error of the host kernel \
                 {cached:.2e}, of forward {forward:.2e}"
            );
            assert!(
                cached <= SCORE_BOUND,
                "v={v} s={s} h={h} diff={diff}: {cached}"
            );
        }
    }
}

#[test]
fn host_kernel_matches_the_exact_formula_on_the_released_checkpoints() {
    let device = Default::default();
    for (kind, checkpoint, vectors) in RELEASED {
        let (Some(ckpt), Some(file)) = (reference(checkpoint), reference(vectors)) else {
            return;
        };
        let (model, config) = load_checkpoint::<CpuBackend>(kind, &ckpt, &device).unwrap();
        let inputs = read_pairs(&file, &config.encoder.input_config()).unwrap();
        let encoded = score_pairs(&model, &config, &inputs, 16, &device).unwrap();
        let (e1, e2) = (&encoded.graph_vectors_1, &encoded.graph_vectors_2);
        let comparator = &model.comparator;
        // 40 graph vectors of the file against all of them, the f64 formula as the oracle.
        let all: Vec<Vec<f32>> = e1.iter().chain(e2).cloned().collect();
        let (worst, forward) = worst_error(comparator, &all[..40], &all);
        // The file's pairs against the scores the published code gave them.
        let host = comparator.to_host().unwrap();
        let (first, second) = (
            comparator.prepare_host(e1, &device).unwrap(),
            comparator.prepare_host(e2, &device).unwrap(),
        );
        let scores = published_scores(&file);
        let mut worst_published = 0f64;
        let mut row = vec![0f32; second.len()];
        for (i, want) in scores.iter().enumerate() {
            let query = host.query(&first, i).unwrap();
            host.score_into(&query, &second, &mut row).unwrap();
            worst_published = worst_published.max((f64::from(row[i]) - want).abs());
        }
        eprintln!(
            "{checkpoint}: {} pairs, max error of the host kernel {worst:.2e}, of forward \
             {forward:.2e}; {} published pairs, max error vs published {worst_published:.2e}",
            40 * all.len(),
            scores.len()
        );
        assert!(worst <= SCORE_BOUND, "{checkpoint}: {worst}");
        assert!(worst_published <= 1e-4, "{checkpoint}: {worst_published}");
    }
}

#[test]
fn mismatched_outputs_and_queries_are_typed_errors() {
    let device = Default::default();
    let comparator = ComparatorConfig::paper().init::<CpuBackend>(&device);
    let small = ComparatorConfig::new()
        .with_vector_size(8)
        .init::<CpuBackend>(&device);
    let db = comparator
        .prepare_host(&vec![vec![1.0; 32]; 3], &device)
        .unwrap();
    let empty = comparator.prepare_host(&[], &device).unwrap();
    assert!(empty.is_empty());
    let host = comparator.to_host().unwrap();
    let query = host.query(&db, 2).unwrap();
    assert!(host.query(&db, 3).is_err());
    assert!(host.score_into(&query, &db, &mut [0.0; 2]).is_err());
    host.score_into(&query, &empty, &mut []).unwrap();
    assert!(host.query(&empty, 0).is_err());
    let other = small.prepare_host(&vec![vec![1.0; 8]; 3], &device).unwrap();
    assert!(host.query(&other, 0).is_err());
    assert!(host.score_into(&query, &other, &mut [0.0; 3]).is_err());
}
