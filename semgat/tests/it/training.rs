//! The fused kernels and the burn-op reference train alike (loss curves of AdamW steps from
//! the same weights), and the fused training does not depend on the thread count.

use crate::common::{jittered, random_input, rng, seeded_model};
use burn::backend::Autodiff;
use burn::module::Module;
use burn::optim::{AdamWConfig, GradientsParams, Optimizer};
use burn::prelude::*;
use burn::record::{BinBytesRecorder, FullPrecisionSettings, Recorder};
use semgat::training::{binary_cross_entropy, step_seed};
use semgat::{
    ComparatorConfig, CpuBackend, EncoderConfig, GraphBatch, Kernels, Model, ModelConfig,
};
use semgraph::ModelInput;

type Train = Autodiff<CpuBackend>;

/// One labelled pair of model inputs.
struct ToyPair {
    first: ModelInput,
    second: ModelInput,
    positive: bool,
}

/// Revisits (a graph and a jittered copy) against different places (two random graphs).
fn toy_pairs(node_num: usize, count: usize) -> Vec<ToyPair> {
    let mut r = rng(11);
    (0..count)
        .map(|i| {
            let first = random_input(&mut r, node_num, node_num - 2, false);
            let positive = i % 2 == 0;
            let second = if positive {
                jittered(&mut r, &first, 0.2)
            } else {
                random_input(&mut r, node_num, node_num - 2, false)
            };
            ToyPair {
                first,
                second,
                positive,
            }
        })
        .collect()
}

/// The learning rate of the curves (the paper's).
const LEARNING_RATE: f64 = 1e-4;

/// How far the fused loss curve may be from the burn-op one (relative to the loss, or to 1).
const TOLERANCE: f64 = 1e-4;

/// Per-step losses of `steps` AdamW steps from `model` on `pairs` (batches taken in order),
/// with the chosen kernels, and the model after the last step.
fn loss_curve(
    mut model: Model<Train>,
    config: &ModelConfig,
    pairs: &[ToyPair],
    (batch, steps): (usize, usize),
    kernels: Kernels,
) -> (Vec<f64>, Model<Train>) {
    let device = Default::default();
    let mut optimizer = AdamWConfig::new()
        .with_epsilon(1e-8)
        .with_weight_decay(1e-2)
        .init();
    let mut losses = Vec::with_capacity(steps);
    for (step, chunk) in pairs.chunks(batch).cycle().take(steps).enumerate() {
        let first: Vec<_> = chunk.iter().map(|p| &p.first).collect();
        let second: Vec<_> = chunk.iter().map(|p| &p.second).collect();
        let g1 = GraphBatch::new(&first, config.encoder.geometry, &device).unwrap();
        let g2 = GraphBatch::new(&second, config.encoder.geometry, &device).unwrap();
        let labels: Vec<f32> = chunk
            .iter()
            .map(|p| f32::from(u8::from(p.positive)))
            .collect();
        let targets =
            Tensor::<Train, 1>::from_data(TensorData::new(labels, [chunk.len()]), &device);
        let seed = step_seed(0, 0, step);
        let (scores, _, _) = model.forward_with(&g1, &g2, kernels, Some(seed));
        let loss = binary_cross_entropy(scores, targets);
        losses.push(loss.clone().into_scalar().elem::<f64>());
        let grads = GradientsParams::from_grads(loss.backward(), &model);
        model = optimizer.step(LEARNING_RATE, model, grads);
    }
    (losses, model)
}

/// Seeded initial weights as bytes, to load into as many independent models as needed
/// (clones of a model share their batch norms' running statistics).
fn initial_weights(config: &ModelConfig) -> Vec<u8> {
    let recorder = BinBytesRecorder::<FullPrecisionSettings>::default();
    let record = seeded_model(config, 9).into_record();
    recorder.record(record, ()).unwrap()
}

/// A model of `config` with the weights `bytes`.
fn with_weights(config: &ModelConfig, bytes: &[u8]) -> Model<Train> {
    let recorder = BinBytesRecorder::<FullPrecisionSettings>::default();
    let device = Default::default();
    let record = recorder.load(bytes.to_vec(), &device).unwrap();
    config.init::<Train>(&device).load_record(record)
}

/// The largest difference between two loss curves, relative to the loss (or to 1).
fn largest_difference(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs() / y.abs().max(1.0))
        .fold(0.0, f64::max)
}

/// Over `steps` steps the model learns, and the fused loss curve of the first `agreeing`
/// steps follows the burn-op path's within [`TOLERANCE`].
fn curves_agree(
    config: &ModelConfig,
    pairs: &[ToyPair],
    batch: usize,
    (steps, agreeing): (usize, usize),
) {
    let weights = initial_weights(config);
    let run = |kernels| {
        let model = with_weights(config, &weights);
        loss_curve(model, config, pairs, (batch, steps), kernels).0
    };
    let (fused, reference) = (run(Kernels::Fused), run(Kernels::TensorOps));
    let worst = largest_difference(&fused[..agreeing], &reference[..agreeing]);
    let all = largest_difference(&fused, &reference);
    eprintln!(
        "{steps} steps of {batch} pairs, k {} of {} nodes, dropout {}: losses {:.4} -> {:.4}, \
         largest difference {worst:.2e} over the first {agreeing} steps, {all:.2e} over all",
        config.encoder.k,
        config.encoder.node_num,
        config.encoder.dropout,
        reference[0],
        reference[steps - 1]
    );
    // The model learns: its loss falls by a hundred times the tolerance, else agreeing
    // curves would say little ...
    let mean = |l: &[f64]| l.iter().sum::<f64>() / l.len() as f64;
    let third = steps / 3;
    let (head, tail) = (mean(&reference[..third]), mean(&reference[steps - third..]));
    assert!(head - tail > 100.0 * TOLERANCE, "losses {reference:.4?}");
    // ... and the fused kernels follow the curve.
    assert!(
        worst <= TOLERANCE,
        "fused {fused:.6?}\nreference {reference:.6?}"
    );
}

/// Both kernels on the paper's model (with and without dropout) and SGPR, every node a
/// neighbour of every node (k = nodes): the curves then test the arithmetic alone. With
/// fewer neighbours than nodes a rounding difference occasionally flips a near-tie in a
/// node's neighbour ranking, a discrete change of ~1e-3 in that step's loss (the ignored
/// full-size test below).
#[test]
fn fused_and_tensor_op_training_follow_the_same_loss_curve() {
    let _autodiff = crate::common::autodiff_lock();
    let pairs = toy_pairs(10, 64);
    for dropout in [0.0, 0.05] {
        let encoder = EncoderConfig::paper()
            .with_node_num(10)
            .with_k(10)
            .with_dropout(dropout);
        let config = ModelConfig::new(encoder, ComparatorConfig::paper());
        curves_agree(&config, &pairs, 8, (50, 50));
    }
}

/// SGPR's EdgeConv takes a maximum over the neighbours, a discrete choice like the kNN's, and
/// its curve drifts apart sooner (printed): the first ten of fifty steps agree.
#[test]
fn fused_and_tensor_op_sgpr_training_follow_the_same_first_steps() {
    let _autodiff = crate::common::autodiff_lock();
    let encoder = EncoderConfig::sgpr().with_node_num(12).with_k(12);
    let config = ModelConfig::new(encoder, ComparatorConfig::sgpr());
    curves_agree(&config, &toy_pairs(12, 256), 32, (50, 10));
}

/// The paper's model at full size with the released dropout: 50 optimiser steps of 128
/// pairs, k = 10 of 50 nodes, the first ten within 1e-4 (the others printed: near-ties in the
/// neighbour rankings, see above). Several minutes:
/// `cargo test --release -p semgat --test it -- --ignored full_size`.
#[test]
#[ignore]
fn full_size_fused_and_tensor_op_training_follow_the_same_loss_curve() {
    let _autodiff = crate::common::autodiff_lock();
    let config = ModelConfig::new(
        EncoderConfig::paper().with_dropout(0.05),
        ComparatorConfig::paper(),
    );
    curves_agree(&config, &toy_pairs(50, 1024), 128, (50, 10));
}

#[test]
fn fused_training_is_the_same_on_any_thread_count() {
    let _autodiff = crate::common::autodiff_lock();
    let config = ModelConfig::new(
        EncoderConfig::paper()
            .with_node_num(16)
            .with_k(5)
            .with_dropout(0.05),
        ComparatorConfig::paper(),
    );
    let pairs = toy_pairs(16, 48);
    let weights = initial_weights(&config);
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let model = with_weights(&config, &weights);
        let (_, trained) =
            pool.install(|| loss_curve(model, &config, &pairs, (16, 6), Kernels::Fused));
        let recorder = BinBytesRecorder::<FullPrecisionSettings>::default();
        recorder.record(trained.into_record(), ()).unwrap()
    };
    let one = run(1);
    assert_eq!(
        one,
        run(3),
        "weights after 6 steps differ between 1 and 3 threads"
    );
}

/// Pairs of a batch with the same score and label get the same loss gradient, bit for bit,
/// at any position, and it is the exact one. With burn-ndarray's `simd` feature the vector
/// body of a division or reciprocal took the hardware estimate (relative error about 4e-6
/// here) and the scalar remainder the exact quotient, so which pairs got which depended on
/// the buffer's alignment, and the paper's model trained differently in every process.
#[test]
fn the_loss_gradient_is_exact_at_every_position_of_the_batch() {
    let _autodiff = crate::common::autodiff_lock();
    let device = Default::default();
    let p = 0.3_f32;
    for n in [1_usize, 7, 32, 33, 128] {
        for label in [0.0_f32, 1.0] {
            let scores = Tensor::<Train, 1>::full([n], p, &device).require_grad();
            let targets = Tensor::<Train, 1>::full([n], label, &device);
            let grads = binary_cross_entropy(scores.clone(), targets).backward();
            let g: Vec<f32> = scores.grad(&grads).unwrap().into_data().to_vec().unwrap();
            // d/dp of -(t ln p + (1 - t) ln(1 - p)) / n.
            let exact = if label == 1.0 {
                -1.0 / (n as f64 * f64::from(p))
            } else {
                1.0 / (n as f64 * (1.0 - f64::from(p)))
            };
            for (i, v) in g.iter().enumerate() {
                let error = ((f64::from(*v) - exact) / exact).abs();
                assert!(
                    error < 1e-6,
                    "batch {n}, label {label}, pair {i}: {v} against {exact} (relative {error:.1e})"
                );
                assert_eq!(
                    v.to_bits(),
                    g[0].to_bits(),
                    "batch {n}, label {label}, pair {i}"
                );
            }
        }
    }
}
