//! Odometry throughput on 64-beam scans of the synthetic street (KITTI's 2083 azimuth steps):
//! feature extraction alone, and a full scan-to-map step (features, map target, registration,
//! map update), for the semantic and the geometric variant.

mod common;

use common::{Street, street_pose};
use criterion::{Criterion, criterion_group, criterion_main};
use semgraph::ClassMap;
use semreg::{ClassPolicy, Odometry, OdometryConfig, SemanticConfig, scan_features};
use std::hint::black_box;

fn scans(n: usize) -> Vec<semgraph::LabelledScan> {
    let street = Street::new(1, 300.0);
    (0..n)
        .map(|i| {
            street.scan(
                &street_pose(1.1 * i as f64, 0.0, 0.002 * i as f64),
                2083,
                0.01,
                i as u64,
            )
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let scans = scans(40);
    let config = OdometryConfig::default();
    let semantic =
        ClassPolicy::semantic(&ClassMap::semantic_kitti(), &SemanticConfig::default()).unwrap();
    c.bench_function("features/semantic", |b| {
        b.iter(|| scan_features(black_box(&scans[10]), &config, &semantic))
    });
    for (name, policy) in [
        ("semantic", semantic.clone()),
        ("geometric", ClassPolicy::geometric()),
    ] {
        // Warm the map on the first 20 scans, then time steps over the next 20 (cycled).
        let mut warm = Odometry::new(config.clone(), policy);
        for scan in &scans[..20] {
            warm.step(scan);
        }
        c.bench_function(&format!("odometry_step/{name}"), |b| {
            b.iter_batched(
                || warm.clone(),
                |mut odometry| {
                    for scan in &scans[20..25] {
                        black_box(odometry.step(scan));
                    }
                },
                criterion::BatchSize::LargeInput,
            )
        });
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10);
    targets = bench
}
criterion_main!(benches);
