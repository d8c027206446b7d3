//! Training throughput through `semgat::training::train`: batches of 128 pairs, AdamW step
//! included, on every core rayon is given (`RAYON_NUM_THREADS`).

mod common;

use burn::backend::Autodiff;
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use semgat::training::{TrainingConfig, train};
use semgat::{CpuBackend, ModelConfig};
use std::hint::black_box;

type Train = Autodiff<CpuBackend>;

fn training(c: &mut Criterion) {
    let device = Default::default();
    let mut group = c.benchmark_group("train");
    group.sample_size(10);
    for (name, config) in [
        ("paper", ModelConfig::paper()),
        ("sgpr", ModelConfig::sgpr()),
    ] {
        // Two optimiser steps of 128 pairs per iteration (model initialisation included).
        let pairs = common::random_pairs(256, config.encoder.node_num, 3);
        let schedule = TrainingConfig::new().with_epochs(1).with_batch_size(128);
        group.throughput(Throughput::Elements(pairs.len() as u64));
        group.bench_function(format!("{name}_two_steps_of_128_pairs"), |b| {
            b.iter(|| {
                let trained =
                    train::<Train>(&config, &pairs, &schedule, &device, &|_, _| {}).unwrap();
                black_box(trained.final_loss)
            })
        });
    }
    group.finish();
}

criterion_group!(benches, training);
criterion_main!(benches);
