//! A few hundred steps on a separable toy set drive the loss down.

use crate::common::{jittered, random_input, rng};
use burn::backend::Autodiff;
use burn::prelude::*;
use semgat::training::{TrainingConfig, train};
use semgat::{ComparatorConfig, CpuBackend, EncoderConfig, GraphBatch, ModelConfig};

type Train = Autodiff<CpuBackend>;

/// Revisits (a graph and a jittered copy) against different places (two random graphs).
fn toy_batches(
    config: &ModelConfig,
    steps: usize,
    device: &burn::tensor::Device<Train>,
) -> Vec<(GraphBatch<Train>, GraphBatch<Train>, Tensor<Train, 1>)> {
    let mut r = rng(11);
    let n = config.encoder.node_num;
    (0..steps)
        .map(|_| {
            let mut first = Vec::new();
            let mut second = Vec::new();
            let mut labels = Vec::new();
            for i in 0..8 {
                let a = random_input(&mut r, n, n - 2, false);
                if i % 2 == 0 {
                    second.push(jittered(&mut r, &a, 0.2));
                    labels.push(1.0f32);
                } else {
                    second.push(random_input(&mut r, n, n - 2, false));
                    labels.push(0.0);
                }
                first.push(a);
            }
            let geometry = config.encoder.geometry;
            let g1 = GraphBatch::new(&first.iter().collect::<Vec<_>>(), geometry, device).unwrap();
            let g2 = GraphBatch::new(&second.iter().collect::<Vec<_>>(), geometry, device).unwrap();
            (g1, g2, Tensor::from_floats(labels.as_slice(), device))
        })
        .collect()
}

fn mean(v: &[f32]) -> f32 {
    v.iter().sum::<f32>() / v.len() as f32
}

#[test]
fn training_on_a_separable_toy_set_drives_the_loss_down() {
    let device = Default::default();
    let model_config = ModelConfig::new(
        EncoderConfig::paper().with_node_num(12).with_k(5),
        ComparatorConfig::paper(),
    );
    let model = model_config.init::<Train>(&device);
    let steps = 300;
    let batches = toy_batches(&model_config, steps, &device);
    let config = TrainingConfig::new(model_config).with_learning_rate(1e-3);
    let (_, losses) = train(model, &config, batches);
    let (start, end) = (mean(&losses[..30]), mean(&losses[steps - 30..]));
    eprintln!("toy training: loss {start:.4} -> {end:.4}");
    assert!(losses.iter().all(|l| l.is_finite()));
    assert!(end < 0.5 * start && end < 0.3, "loss {start} -> {end}");
}
