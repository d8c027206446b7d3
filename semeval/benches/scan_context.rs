//! Scan Context: building the descriptor of a 120k-point scan, and comparing two
//! descriptors with the full 60-shift search; Semantic Scan Context: building it from a
//! labelled 120k-point scan spread as a LiDAR spreads it, and one comparison (alignment,
//! binning of the moved points, score), with and without the ICP; on one core.

use criterion::{Criterion, criterion_group, criterion_main};
use rand::{Rng, SeedableRng};
use semeval::{ScanContext, ScanContextConfig, SemanticScanContext, SscConfig};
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

/// A labelled scan of `n` points spread as a LiDAR spreads them, densest near the sensor
/// (range log-uniform in 2-60 m): two thirds ground (road, sidewalk, terrain), the rest
/// building, fence, vegetation, trunk and pole; SemanticKITTI learning classes.
fn labelled_scan(n: usize, seed: u64) -> (Vec<[f32; 3]>, Vec<u8>) {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|k| {
            let r = 2.0 * 30f32.powf(rng.random_range(0.0..1.0));
            let a: f32 = rng.random_range(0.0..std::f32::consts::TAU);
            let (z, class) = if k % 3 == 0 {
                (
                    rng.random_range(-1.7..6.0),
                    [13u8, 14, 15, 16, 18][rng.random_range(0..5)],
                )
            } else {
                (-1.73, [9u8, 11, 17][rng.random_range(0..3)])
            };
            ([r * a.cos(), r * a.sin(), z], class)
        })
        .unzip()
}

fn bench_ssc(c: &mut Criterion) {
    let config = SscConfig::semantic_kitti();
    let (xyz, labels) = labelled_scan(120_000, 1);
    c.bench_function("ssc build 120k points", |b| {
        b.iter(|| SemanticScanContext::new(black_box(&xyz), &labels, &config))
    });
    let (other, other_labels) = labelled_scan(120_000, 2);
    let a = SemanticScanContext::new(&xyz, &labels, &config).expect("descriptor");
    let b = SemanticScanContext::new(&other, &other_labels, &config).expect("descriptor");
    c.bench_function("ssc compare 50x360", |bench| {
        bench.iter(|| black_box(&a).compare(black_box(&b)))
    });
    let mut no_icp = config.clone();
    no_icp.grid.iterations = 0;
    let a0 = SemanticScanContext::new(&xyz, &labels, &no_icp).expect("descriptor");
    let b0 = SemanticScanContext::new(&other, &other_labels, &no_icp).expect("descriptor");
    c.bench_function("ssc compare 50x360 no icp", |bench| {
        bench.iter(|| black_box(&a0).compare(black_box(&b0)))
    });
}

criterion_group!(benches, bench, bench_ssc);
criterion_main!(benches);
