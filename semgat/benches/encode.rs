//! Encoding throughput of the paper's model: 50-node graphs in batches of 64, one core.

mod common;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use semgat::{CpuBackend, GraphBatch, ModelConfig};
use std::hint::black_box;

fn encode(c: &mut Criterion) {
    let device = Default::default();
    let mut group = c.benchmark_group("encode");
    for (name, config) in [
        ("paper", ModelConfig::paper()),
        ("sgpr", ModelConfig::sgpr()),
    ] {
        let model = config.init::<CpuBackend>(&device);
        let n = config.encoder.node_num;
        let inputs = common::random_inputs(64, n, n.min(50), 1);
        let refs: Vec<_> = inputs.iter().collect();
        group.throughput(Throughput::Elements(64));
        group.bench_function(format!("{name}_{n}_columns_batch_64"), |b| {
            b.iter(|| {
                let batch =
                    GraphBatch::<CpuBackend>::new(&refs, config.encoder.geometry, &device).unwrap();
                black_box(model.encoder.forward(&batch))
            })
        });
    }
    group.finish();
}

criterion_group!(benches, encode);
criterion_main!(benches);
