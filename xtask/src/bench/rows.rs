//! The seeded workloads of `cargo xtask bench`, one per figure.

use super::Row;
use anyhow::Context;
use burn::prelude::*;
use semgat::training::{GraphPairs, Run, TrainingConfig, train_on};
use semgat::vsg::VsgIndex;
use semgat::{BackendJob, CpuBackend, Device, FusedBackend, ModelConfig};
use semgraph::ModelInput;
use semgraph::synthetic::{random_inputs, suburban_scan};
use semgraph::{GraphConfig, build_graph};
use semsim::{LidarConfig, Trajectory, World, WorldConfig, simulate_scan};
use std::hint::black_box;
use std::time::Instant;

/// Measures one figure (in its unit: per second, milliseconds or bytes); training and
/// encoding on `device`.
pub fn measure(row: Row, quick: bool, device: Device) -> anyhow::Result<f64> {
    match row {
        Row::Train => train_pairs_per_s(quick, device),
        Row::Encode => encode_graphs_per_s(quick, device),
        Row::Compare => compare_per_s(quick),
        Row::GraphBuild => graph_build_ms(quick),
        Row::Simulate => sim_scans_per_s(quick),
        Row::TrainMemory => train_peak_rss_bytes(quick),
        Row::RetrievalQuery => retrieval_query_ms(quick),
    }
}

/// One VSG query (signature ranking, the best 25 verified, the fused scores) against 4,500
/// stored scans of 40 nodes (seeded random graphs; 450 quick), the paper's untrained model
/// as the network.
fn retrieval_query_ms(quick: bool) -> anyhow::Result<f64> {
    let (stored, reps) = if quick { (450, 3) } else { (4_500, 21) };
    let device = Default::default();
    let model = ModelConfig::paper().init::<CpuBackend>(&device);
    let index = VsgIndex::synthetic(&model, stored + 1, &device)?;
    let seconds = median_seconds(reps, || {
        black_box(index.query(stored, stored)?);
        Ok(())
    })?;
    Ok(seconds * 1e3)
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

/// Nodes of the synthetic training graphs: more than the paper's 50, so that every draw
/// subsamples, as on real scans.
const TRAIN_GRAPH_NODES: usize = 60;

/// One epoch of the recipe's entry point over `pairs` in batches of `batch` (node
/// subsampling and augmentation redrawn, AdamW step included), the paper's model.
fn train_epoch(pairs: &GraphPairs, batch: usize, device: Device) -> anyhow::Result<()> {
    let config = ModelConfig::paper();
    let training = TrainingConfig::new().with_epochs(1).with_batch_size(batch);
    let run = Run::new(&config, &training, pairs);
    train_on(&run, device, &mut |_| {})?;
    Ok(())
}

/// `batch * steps` training pairs over as many graphs again.
fn train_workload(batch: usize, steps: usize, seed: u64) -> GraphPairs {
    GraphPairs::random(batch * steps, 2 * batch * steps, TRAIN_GRAPH_NODES, seed)
}

fn train_pairs_per_s(quick: bool, device: Device) -> anyhow::Result<f64> {
    let (batch, steps, reps) = if quick { (4, 1, 1) } else { (128, 4, 2) };
    let pairs = train_workload(batch, steps, 1);
    let seconds = median_seconds(reps, || train_epoch(&pairs, batch, device))?;
    Ok(pairs.len() as f64 / seconds)
}

/// The peak resident set of training while a set of 36k pairs over 5,000 graphs (the size of
/// the published training lists of 01 03 04 09 10) is held: an epoch of a few steps of the
/// recipe beside it (a step's memory does not grow with the epoch's length: batches are drawn
/// one at a time).
fn train_peak_rss_bytes(quick: bool) -> anyhow::Result<f64> {
    let (count, graphs, batch, steps) = if quick {
        (64, 64, 4, 1)
    } else {
        (36_000, 5_000, 128, 2)
    };
    let held = GraphPairs::random(count, graphs, TRAIN_GRAPH_NODES, 2);
    train_epoch(&train_workload(batch, steps, 3), batch, Device::Cpu)?;
    black_box(&held);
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

fn encode_graphs_per_s(quick: bool, device: Device) -> anyhow::Result<f64> {
    /// The paper's untrained model encoding `inputs`, `reps` times after one untimed run.
    struct Encode {
        inputs: Vec<ModelInput>,
        reps: usize,
    }
    impl BackendJob for Encode {
        type Output = anyhow::Result<f64>;
        fn run<B: FusedBackend>(self, device: &B::Device) -> anyhow::Result<f64> {
            let config = ModelConfig::paper();
            let model = config.init::<B>(device);
            let batch = self.inputs.len();
            median_seconds(self.reps, || {
                black_box(
                    model
                        .encoder
                        .encode(&self.inputs, &config.encoder, batch, device)?,
                );
                Ok(())
            })
        }
    }
    let (batch, reps) = if quick { (4, 1) } else { (64, 15) };
    let n = ModelConfig::paper().encoder.node_num;
    let inputs = random_inputs(batch, n, n.min(50), 1);
    let seconds = device.run(Encode { inputs, reps })??;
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
