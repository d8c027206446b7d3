//! A few hundred steps on a separable toy set drive the loss down.

use crate::common::{jittered, random_input, rng};
use burn::backend::Autodiff;
use semgat::training::{TrainingConfig, TrainingPair, train};
use semgat::{ComparatorConfig, CpuBackend, EncoderConfig, ModelConfig};

type Train = Autodiff<CpuBackend>;

/// Revisits (a graph and a jittered copy) against different places (two random graphs).
fn toy_pairs(node_num: usize, count: usize) -> Vec<TrainingPair> {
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
            TrainingPair {
                first,
                second,
                positive,
            }
        })
        .collect()
}

#[test]
fn training_on_a_separable_toy_set_drives_the_loss_down() {
    let device = Default::default();
    let model = ModelConfig::new(
        EncoderConfig::paper().with_node_num(12).with_k(5),
        ComparatorConfig::paper(),
    );
    // 240 pairs in batches of 8: 30 steps an epoch, 300 steps in all.
    let pairs = toy_pairs(12, 240);
    let training = TrainingConfig::new()
        .with_epochs(10)
        .with_batch_size(8)
        .with_learning_rate(1e-3);
    let trained = train::<Train>(&model, &pairs, &training, &device, &|_, _| {}).unwrap();
    let losses = &trained.epoch_losses;
    eprintln!("toy training: epoch losses {losses:.4?}");
    assert!(losses.iter().all(|l| l.is_finite()));
    let (start, end) = (losses[0], trained.final_loss);
    assert!(end < 0.5 * start && end < 0.3, "loss {start} -> {end}");
}
