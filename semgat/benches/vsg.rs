//! VSG's query speed: one query scan against 4,500 stored scans (a KITTI sequence's worth),
//! ranked by signature and its best 25 verified by graph matching, one core.
//!
//! `RAYON_NUM_THREADS=1 cargo bench --workspace --bench vsg`

use criterion::{Criterion, criterion_group, criterion_main};
use semgat::vsg::{VsgConfig, VsgIndex};
use semgat::{CpuBackend, ModelConfig};
use semgraph::synthetic::random_graphs;
use std::hint::black_box;

/// Stored scans.
const STORED: usize = 4_500;

fn bench(c: &mut Criterion) {
    let device = Default::default();
    let model = ModelConfig::paper().init::<CpuBackend>(&device);
    // Random graphs of 40 nodes of every class within 40 m, as the index holds them; the
    // query is one more.
    let graphs = random_graphs(STORED + 1, 40, 3);
    let vectors = semgraph::synthetic::random_vectors(STORED + 1, 32, 4);
    let index = VsgIndex::new(
        &model,
        VsgConfig::semantic_kitti(),
        graphs,
        &vectors,
        &device,
    )
    .expect("index");
    c.bench_function("vsg_query_vs_4500_stored", |b| {
        b.iter(|| black_box(index.query(black_box(STORED), STORED).expect("query")))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
