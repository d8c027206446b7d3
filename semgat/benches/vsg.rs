//! VSG's query speed: one query scan against 4,500 stored scans (a KITTI sequence's worth),
//! ranked by signature and its best 25 verified by graph matching, one core.
//!
//! `RAYON_NUM_THREADS=1 cargo bench --workspace --bench vsg`

use criterion::{Criterion, criterion_group, criterion_main};
use semgat::vsg::VsgIndex;
use semgat::{CpuBackend, ModelConfig};
use std::hint::black_box;

/// Stored scans.
const STORED: usize = 4_500;

fn bench(c: &mut Criterion) {
    let device = Default::default();
    let model = ModelConfig::paper().init::<CpuBackend>(&device);
    // The stored scans and the query, one more.
    let index = VsgIndex::synthetic(&model, STORED + 1, &device).expect("index");
    c.bench_function("vsg_query_vs_4500_stored", |b| {
        b.iter(|| black_box(index.query(black_box(STORED), STORED).expect("query")))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
