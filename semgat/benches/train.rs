//! Training throughput through `semgat::training::train` with the published recipe (node
//! subsampling and augmentation redrawn, AdamW step included): batches of 128 pairs, on every
//! core rayon is given (`RAYON_NUM_THREADS`).

use burn::backend::Autodiff;
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use semgat::training::{GraphPairs, Run, TrainingConfig, train};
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
        let pairs = GraphPairs::random(256, 512, config.encoder.node_num + 10, 3);
        let settings = TrainingConfig::new().with_epochs(1).with_batch_size(128);
        let run = Run::new(&config, &settings, &pairs);
        group.throughput(Throughput::Elements(pairs.len() as u64));
        group.bench_function(format!("{name}_two_steps_of_128_pairs"), |b| {
            b.iter(|| {
                let trained = train::<Train>(&run, &device, &mut |_| {}).unwrap();
                black_box(trained.history.final_loss())
            })
        });
    }
    group.finish();
}

criterion_group!(benches, training);
criterion_main!(benches);
