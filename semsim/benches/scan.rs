//! Scans per second: one HDL-64E scan (about 125k points) of the generated drive "00", world
//! gathering, BVH build and ray casting on one core, with every phenomenon on and with all
//! of them off; a 16-scan batch on all cores; and building the world.
//!
//! `cargo bench -p semsim --bench scan`

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use rayon::prelude::*;
use semsim::{
    Phenomenon, SensorPath, SequenceOptions, Trajectory, World, WorldConfig, simulate_sweep,
};
use std::hint::black_box;

/// The options of sequence 00 with exactly the phenomena `on`.
fn options(on: &[Phenomenon]) -> SequenceOptions {
    let mut options = SequenceOptions::new("unused", "00");
    options.set_phenomena(on);
    options
}

fn bench_scan(c: &mut Criterion) {
    let trajectory = Trajectory::generated("00");
    let poses = trajectory.lidar_poses();
    let mut group = c.benchmark_group("semsim");
    group.sample_size(20);
    group.throughput(Throughput::Elements(1));
    for (name, on) in [
        ("hdl64_scan_one_core", Phenomenon::ALL.to_vec()),
        ("hdl64_scan_one_core_baseline", Vec::new()),
    ] {
        let o = options(&on);
        let world = World::new(&poses, o.lidar.mount_height, o.world.clone());
        let path = SensorPath::new(&trajectory, &o.body_motion, 0);
        let mut frame = 0;
        group.bench_function(name, |b| {
            b.iter(|| {
                frame = (frame + 37) % poses.len();
                black_box(simulate_sweep(&world, &o.lidar, &path, frame, frame as u64))
            })
        });
    }
    let o = options(&Phenomenon::ALL);
    let world = World::new(&poses, o.lidar.mount_height, o.world.clone());
    let path = SensorPath::new(&trajectory, &o.body_motion, 0);
    group.throughput(Throughput::Elements(16));
    group.sample_size(10);
    group.bench_function("hdl64_16_scans_all_cores", |b| {
        b.iter(|| {
            let n: usize = (0..16)
                .into_par_iter()
                .map(|k| {
                    let f = (k * 97) % poses.len();
                    simulate_sweep(&world, &o.lidar, &path, f, f as u64)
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
                o.lidar.mount_height,
                WorldConfig::default(),
            ))
        })
    });
}

criterion_group!(benches, bench_scan);
criterion_main!(benches);
