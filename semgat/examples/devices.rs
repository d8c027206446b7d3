//! The same work on every device this build has: the paper's model (untrained weights, saved
//! once and loaded on each device) encodes 64 graphs of 50 nodes, then trains two epochs of
//! two optimiser steps of 128 pairs (the first compiles wgpu's kernels, the second is
//! timed), on the CPU and, with the `wgpu` feature and an adapter, on burn-wgpu. Prints each
//! device's graphs/s and training pairs/s, and how far wgpu's graph vectors are from the
//! CPU's. The work is written once, generic over the backend, and handed to a `Device`.
//!
//! `cargo run -p semgat --example devices` (the CPU; wgpu reports why it cannot run)
//! `cargo run -p semgat --features wgpu --example devices` (both)

use semgat::training::{GraphPairs, Run, TrainingConfig, train_on};
use semgat::{BackendJob, CpuBackend, Device, FusedBackend, ModelConfig, checkpoint};
use semgraph::ModelInput;
use std::path::Path;
use std::time::Instant;

/// Loads the model record `stem` and encodes `inputs` once untimed, then `reps` times: the
/// vectors and the median graphs/s.
struct Encode<'a> {
    stem: &'a Path,
    inputs: &'a [ModelInput],
    reps: usize,
}

impl BackendJob for Encode<'_> {
    type Output = semgat::Result<(Vec<Vec<f32>>, f64)>;

    fn run<B: FusedBackend>(self, device: &B::Device) -> Self::Output {
        let (model, config) = checkpoint::load::<B>(self.stem, device)?;
        let batch = self.inputs.len();
        let vectors = model
            .encoder
            .encode(self.inputs, &config.encoder, batch, device)?;
        let mut rates = Vec::with_capacity(self.reps);
        for _ in 0..self.reps {
            let start = Instant::now();
            model
                .encoder
                .encode(self.inputs, &config.encoder, batch, device)?;
            rates.push(batch as f64 / start.elapsed().as_secs_f64());
        }
        rates.sort_by(f64::total_cmp);
        Ok((vectors, rates[rates.len() / 2]))
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = tempfile::tempdir()?;
    let stem = dir.path().join("model");
    let model = ModelConfig::paper();
    checkpoint::save(
        &model.init::<CpuBackend>(&Default::default()),
        &model,
        &stem,
    )?;
    let inputs = semgraph::synthetic::random_inputs(64, 50, 50, 1);
    let pairs = GraphPairs::random(256, 512, 60, 2);
    let training = TrainingConfig::new().with_epochs(2).with_batch_size(128);
    let mut cpu_vectors = None;
    for device in Device::ALL {
        let adapter = match device.describe() {
            Ok(adapter) => adapter,
            Err(e) => {
                println!("{device}: cannot run here: {e}");
                continue;
            }
        };
        let (vectors, graphs_per_s) = device.run(Encode {
            stem: &stem,
            inputs: &inputs,
            reps: 5,
        })??;
        let history = train_on(&Run::new(&model, &training, &pairs), device, &mut |_| {})?;
        let epoch = history.epochs.last().ok_or("no epoch was trained")?;
        println!(
            "{device} ({adapter}): encoding {graphs_per_s:.0} graphs/s; training {:.0} pairs/s \
             (loss {:.4})",
            epoch.pairs_per_second, epoch.mean_loss
        );
        match &cpu_vectors {
            None => cpu_vectors = Some(vectors),
            Some(cpu) => {
                let worst = vectors
                    .iter()
                    .flatten()
                    .zip(cpu.iter().flatten())
                    .map(|(a, b)| (a - b).abs())
                    .fold(0f32, f32::max);
                println!("{device}: graph vectors within {worst:.2e} of the CPU's");
            }
        }
    }
    Ok(())
}
