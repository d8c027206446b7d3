//! Scans per second: one HDL-64E scan (about 125k points) of the generated loop "00",
//! world gathering, BVH build and ray casting on one core; and a 16-scan batch on all cores.
//!
//! `cargo bench -p semsim --bench scan`

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use rayon::prelude::*;
use semsim::{LidarConfig, Trajectory, World, WorldConfig, simulate_scan};
use std::hint::black_box;

fn bench_scan(c: &mut Criterion) {
    let trajectory = Trajectory::generated("00");
    let poses = trajectory.lidar_poses();
    let lidar = LidarConfig::hdl64();
    let world = World::new(&poses, lidar.mount_height, WorldConfig::default());
    let mut group = c.benchmark_group("semsim");
    group.sample_size(20);
    group.throughput(Throughput::Elements(1));
    let mut frame = 0;
    group.bench_function("hdl64_scan_one_core", |b| {
        b.iter(|| {
            frame = (frame + 37) % poses.len();
            black_box(simulate_scan(
                &world,
                &lidar,
                &poses[frame],
                0.0,
                frame as u64,
            ))
        })
    });
    group.throughput(Throughput::Elements(16));
    group.sample_size(10);
    group.bench_function("hdl64_16_scans_all_cores", |b| {
        b.iter(|| {
            let n: usize = (0..16)
                .into_par_iter()
                .map(|k| {
                    let f = (k * 97) % poses.len();
                    simulate_scan(&world, &lidar, &poses[f], 0.0, f as u64)
                        .scan
                        .len()
                })
                .sum();
            black_box(n)
        })
    });
    group.finish();
    c.bench_function("semsim/world_build_generated_00", |b| {
        b.iter(|| {
            black_box(World::new(
                &poses,
                lidar.mount_height,
                WorldConfig::default(),
            ))
        })
    });
}

criterion_group!(benches, bench_scan);
criterion_main!(benches);
