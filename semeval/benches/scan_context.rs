//! Scan Context: building the descriptor of a 120k-point scan, and comparing two
//! descriptors with the full 60-shift search, on one core.

use criterion::{Criterion, criterion_group, criterion_main};
use rand::{Rng, SeedableRng};
use semeval::{ScanContext, ScanContextConfig};
use std::hint::black_box;

/// A seeded scan of `n` points: ground out to 60 m and walls of random height, remissions.
fn scan(n: usize, seed: u64) -> (Vec<[f32; 3]>, Vec<f32>) {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let xyz = (0..n)
        .map(|k| {
            let r: f32 = rng.random_range(2.0..60.0);
            let a: f32 = rng.random_range(0.0..std::f32::consts::TAU);
            let z = if k % 3 == 0 {
                rng.random_range(-1.7..6.0)
            } else {
                -1.73
            };
            [r * a.cos(), r * a.sin(), z]
        })
        .collect();
    let remission = (0..n).map(|_| rng.random_range(0.0..1.0)).collect();
    (xyz, remission)
}

fn bench(c: &mut Criterion) {
    let config = ScanContextConfig::scan_context();
    let (xyz, remission) = scan(120_000, 1);
    c.bench_function("scan_context build 120k points", |b| {
        b.iter(|| ScanContext::new(black_box(&xyz), &remission, &config))
    });
    let (other, other_remission) = scan(120_000, 2);
    let a = ScanContext::new(&xyz, &remission, &config).expect("descriptor");
    let b = ScanContext::new(&other, &other_remission, &config).expect("descriptor");
    c.bench_function("scan_context align 20x60 (60 shifts)", |bench| {
        bench.iter(|| black_box(&a).align(black_box(&b)))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
