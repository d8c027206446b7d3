//! The seeded workloads of `cargo xtask bench`, one per figure.

use super::Row;
use anyhow::Context;
use burn::backend::Autodiff;
use burn::prelude::*;
use semgat::training::{GraphPair, GraphPairs, Run, TrainingConfig};
use semgat::{CpuBackend, ModelConfig};
use semgraph::synthetic::{random_inputs, suburban_scan};
use semgraph::{GraphConfig, build_graph};
use semsim::{LidarConfig, Trajectory, World, WorldConfig, simulate_scan};
use std::hint::black_box;
use std::time::Instant;

/// Measures one figure (in its unit: per second, milliseconds or bytes).
pub fn measure(row: Row, quick: bool) -> anyhow::Result<f64> {
    match row {
        Row::Train => train_pairs_per_s(quick),
        Row::Encode => encode_graphs_per_s(quick),
        Row::Compare => compare_per_s(quick),
        Row::GraphBuild => graph_build_ms(quick),
        Row::Simulate => sim_scans_per_s(quick),
        Row::TrainMemory => train_peak_rss_bytes(quick),
    }
}

/// Runs `work` once untimed, then `reps` times, and returns the median seconds of a run.
fn median_seconds(
    reps: usize,
    mut work: impl FnMut() -> anyhow::Result<()>,
) -> anyhow::Result<f64> {
    work()?;
    let mut times = Vec::with_capacity(reps);
    for _ in 0..reps.max(1) {
        let start = Instant::now();
        work()?;
        times.push(start.elapsed().as_secs_f64());
    }
    times.sort_by(f64::total_cmp);
    Ok(times[times.len() / 2])
}

/// `count` seeded pairs over 16 semantic graphs of synthetic suburban scans, every other
/// one labelled a revisit (graphs are stored once, as training holds them).
fn synthetic_pairs(count: usize, seed: u64) -> anyhow::Result<GraphPairs> {
    let mut pairs = GraphPairs::new();
    let graphs = 16;
    for k in 0..graphs {
        let scan = suburban_scan(20_000, seed ^ k as u64);
        pairs.push_graph(build_graph(&scan, &GraphConfig::default(), None));
    }
    for i in 0..count {
        pairs.push_pair(GraphPair {
            first: i % graphs,
            second: (i * 7 + 3) % graphs,
            positive: i % 2 == 0,
        })?;
    }
    Ok(pairs)
}

/// One epoch of the ordinary training entry point over `pairs` (the only call into
/// training here, so that it follows that API).
fn train_epoch(pairs: &GraphPairs, batch_size: usize) -> anyhow::Result<()> {
    let training = TrainingConfig::new()
        .with_epochs(1)
        .with_batch_size(batch_size);
    let model = ModelConfig::paper();
    let run = Run::new(&model, &training, pairs);
    semgat::training::train::<Autodiff<CpuBackend>>(&run, &Default::default(), &mut |_| {})?;
    Ok(())
}

fn train_pairs_per_s(quick: bool) -> anyhow::Result<f64> {
    let (batch, steps, reps) = if quick { (4, 1, 1) } else { (128, 2, 2) };
    let pairs = synthetic_pairs(batch * steps, 1)?;
    let seconds = median_seconds(reps, || train_epoch(&pairs, batch))?;
    Ok((batch * steps) as f64 / seconds)
}

/// The resident set of 36k training pairs plus a few training steps on them.
fn train_peak_rss_bytes(quick: bool) -> anyhow::Result<f64> {
    let (count, batch, steps) = if quick { (64, 4, 1) } else { (36_000, 128, 2) };
    let pairs = synthetic_pairs(count, 2)?;
    train_epoch(&synthetic_pairs(batch * steps, 2)?, batch)?;
    black_box(&pairs);
    peak_rss_bytes()
}

/// This process's peak resident set (`VmHWM` of `/proc/self/status`).
fn peak_rss_bytes() -> anyhow::Result<f64> {
    let status = std::fs::read_to_string("/proc/self/status")
        .context("reading /proc/self/status (peak memory is measured on Linux only)")?;
    let kib: f64 = status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .context("no VmHWM in /proc/self/status")?;
    Ok(kib * 1024.0)
}

fn encode_graphs_per_s(quick: bool) -> anyhow::Result<f64> {
    let (batch, reps) = if quick { (4, 1) } else { (64, 15) };
    let device = Default::default();
    let config = ModelConfig::paper();
    let model = config.init::<CpuBackend>(&device);
    let n = config.encoder.node_num;
    let inputs = random_inputs(batch, n, n.min(50), 1);
    let seconds = median_seconds(reps, || {
        black_box(
            model
                .encoder
                .encode(&inputs, &config.encoder, batch, &device)?,
        );
        Ok(())
    })?;
    Ok(batch as f64 / seconds)
}

fn compare_per_s(quick: bool) -> anyhow::Result<f64> {
    let (db_len, reps) = if quick { (1_024, 1) } else { (65_536, 31) };
    let device = Default::default();
    let comparator = semgat::ComparatorConfig::paper().init::<CpuBackend>(&device);
    let vectors = |n: usize, seed: u64| {
        <CpuBackend as burn::tensor::backend::Backend>::seed(&device, seed);
        Tensor::<CpuBackend, 2>::random(
            [n, 32],
            burn::tensor::Distribution::Normal(0.0, 5.0),
            &device,
        )
    };
    let db = comparator.prepare(vectors(db_len, 2)).to_host()?;
    let queries = comparator.prepare(vectors(1, 3)).to_host()?;
    let host = comparator.to_host()?;
    let query = host.query(&queries, 0)?;
    let mut scores = vec![0.0; db.len()];
    let seconds = median_seconds(reps, || {
        host.score_into(&query, &db, &mut scores)?;
        black_box(&scores);
        Ok(())
    })?;
    Ok(db_len as f64 / seconds)
}

fn graph_build_ms(quick: bool) -> anyhow::Result<f64> {
    let (points, reps) = if quick { (12_000, 1) } else { (120_000, 21) };
    let scan = suburban_scan(points, 1);
    let config = GraphConfig::default();
    let seconds = median_seconds(reps, || {
        black_box(build_graph(&scan, &config, None));
        Ok(())
    })?;
    Ok(seconds * 1e3)
}

fn sim_scans_per_s(quick: bool) -> anyhow::Result<f64> {
    let reps = if quick { 1 } else { 9 };
    let mut lidar = LidarConfig::hdl64();
    if quick {
        lidar.azimuth_steps = 64;
    }
    let poses = Trajectory::generated("00").lidar_poses();
    let world = World::new(&poses, lidar.mount_height, WorldConfig::default());
    let mut frame = 0;
    let seconds = median_seconds(reps, || {
        frame = (frame + 37) % poses.len();
        black_box(simulate_scan(
            &world,
            &lidar,
            &poses[frame],
            0.0,
            frame as u64,
        ));
        Ok(())
    })?;
    Ok(1.0 / seconds)
}
