//! Trains on seeded random pairs through `semgat::training::train` and prints the pairs per
//! second; run it under `/usr/bin/time -v` for the peak memory.
//!
//! `cargo run --release -p semgat --example train_throughput -- [paper|sgpr] PAIRS EPOCHS`

#[path = "../benches/common.rs"]
mod common;

use burn::backend::Autodiff;
use semgat::training::{TrainingConfig, train};
use semgat::{CpuBackend, ModelConfig};
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let config = match args.first().map(String::as_str) {
        Some("sgpr") => ModelConfig::sgpr(),
        _ => ModelConfig::paper(),
    };
    let count: usize = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(1024);
    let epochs: usize = args.get(2).and_then(|a| a.parse().ok()).unwrap_or(1);
    let pairs = common::random_pairs(count, config.encoder.node_num, 7);
    let schedule = TrainingConfig::new()
        .with_epochs(epochs)
        .with_batch_size(128);
    let device = Default::default();
    let start = Instant::now();
    let trained =
        match train::<Autodiff<CpuBackend>>(&config, &pairs, &schedule, &device, &|_, _| {}) {
            Ok(t) => t,
            Err(e) => {
                eprintln!("training failed: {e}");
                std::process::exit(1);
            }
        };
    let seconds = start.elapsed().as_secs_f64();
    println!(
        "{} pairs x {epochs} epochs in {seconds:.2} s: {:.1} pairs/s, threads {}, final loss {:.4}",
        count,
        (count * epochs) as f64 / seconds,
        rayon_threads(),
        trained.final_loss
    );
}

fn rayon_threads() -> String {
    std::env::var("RAYON_NUM_THREADS").unwrap_or_else(|_| "all".into())
}
