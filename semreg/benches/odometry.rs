//! Odometry throughput on 64-beam scans simulated by `semsim` (generated drive 00, every
//! phenomenon on, KITTI's 2083 azimuth steps): feature extraction alone, and a full
//! scan-to-map step (features, deskewing, map target, registration, map update), for the
//! semantic and the geometric variant.

use criterion::{Criterion, criterion_group, criterion_main};
use semgraph::{ClassMap, LabelledScan};
use semreg::{ClassPolicy, Odometry, OdometryConfig, SemanticConfig, scan_features};
use semsim::{FrameSimulator, SequenceOptions, Trajectory};
use std::hint::black_box;

/// Frames `0..n` of the generated drive 00 (8 m/s cruising, corners).
fn scans(n: usize) -> Vec<LabelledScan> {
    let options = SequenceOptions::new("", "00");
    let simulator = FrameSimulator::new(&Trajectory::generated("00"), &options)
        .expect("the default simulator options are valid");
    (0..n)
        .map(|frame| {
            let s = simulator.scan(frame);
            LabelledScan {
                scan: s.scan,
                labels: s.labels,
                dropped_non_finite: 0,
            }
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let scans = scans(40);
    let config = OdometryConfig::default();
    let semantic = ClassPolicy::semantic(&ClassMap::semantic_kitti(), &SemanticConfig::default())
        .expect("the paper's classes are known");
    c.bench_function("features/semantic", |b| {
        b.iter(|| scan_features(black_box(&scans[10]), &config, &semantic))
    });
    for (name, policy) in [
        ("semantic", semantic.clone()),
        ("geometric", ClassPolicy::geometric()),
    ] {
        // Warm the map on the first 20 scans, then time steps over the next 20.
        let mut warm = Odometry::new(config.clone(), policy);
        for scan in &scans[..20] {
            warm.step(scan);
        }
        c.bench_function(&format!("odometry_step/{name}"), |b| {
            b.iter_batched(
                || warm.clone(),
                |mut odometry| {
                    for scan in &scans[20..] {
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
