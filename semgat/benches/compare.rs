//! Comparison throughput of cached graph vectors with the paper's comparator, one core.
//!
//! `RAYON_NUM_THREADS=1 taskset -c 1 cargo bench -p semgat --bench compare`

use burn::prelude::*;
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use semgat::{ComparatorConfig, CpuBackend};
use std::hint::black_box;

fn vectors(n: usize, seed: u64) -> Tensor<CpuBackend, 2> {
    let device = Default::default();
    <CpuBackend as burn::tensor::backend::Backend>::seed(&device, seed);
    Tensor::random(
        [n, 32],
        burn::tensor::Distribution::Normal(0.0, 5.0),
        &device,
    )
}

fn compare(c: &mut Criterion) {
    let device = Default::default();
    let comparator = ComparatorConfig::paper().init::<CpuBackend>(&device);
    let mut group = c.benchmark_group("compare");
    // A query scan against a database of cached vectors (the loop-closure search), on the
    // host kernel: the query prepared once, scores written into a reused buffer.
    let host = comparator.to_host().expect("host weights");
    let db = comparator.prepare(vectors(65_536, 2));
    let queries = comparator.prepare(vectors(16, 3));
    let (host_db, host_queries) = (
        db.to_host().expect("host vectors"),
        queries.to_host().expect("host vectors"),
    );
    let query = host.query(&host_queries, 0).expect("query");
    let mut scores = vec![0.0; host_db.len()];
    group.throughput(Throughput::Elements(65_536));
    group.bench_function("host_one_query_vs_65536_cached", |b| {
        b.iter(|| {
            host.score_into(black_box(&query), &host_db, &mut scores)
                .expect("scores");
            black_box(&scores);
        })
    });
    // The same on burn tensor ops (any backend).
    let one = comparator.prepare(vectors(1, 3));
    group.bench_function("tensor_one_query_vs_65536_cached", |b| {
        b.iter(|| black_box(comparator.score_matrix(&one, &db)))
    });
    let small_db = comparator
        .prepare(vectors(4_096, 5))
        .to_host()
        .expect("host vectors");
    group.throughput(Throughput::Elements(16 * 4_096));
    group.bench_function("host_16_queries_vs_4096_cached", |b| {
        b.iter(|| black_box(host.score_matrix(&host_queries, &small_db).expect("scores")))
    });
    // Arbitrary pairs, row by row, with the exact (unexpanded) formula.
    let (e1, e2) = (vectors(4_096, 6), vectors(4_096, 7));
    group.throughput(Throughput::Elements(4_096));
    group.bench_function("4096_pairs_exact", |b| {
        b.iter(|| black_box(comparator.forward(e1.clone(), e2.clone())))
    });
    group.finish();
}

criterion_group!(benches, compare);
criterion_main!(benches);
