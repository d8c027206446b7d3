//! `cargo xtask reproduce`: simulate, build graphs and pairs, train, evaluate, report.

use crate::progress::StageBars;
use burn::backend::Autodiff;
use semgat::CpuBackend;
use std::path::PathBuf;
use xtask::pipeline::{ReproduceConfig, reproduce};

/// Flags of `cargo xtask reproduce`.
#[derive(clap::Args)]
pub struct Args {
    /// The quick run on generated synthetic loops (no dataset needed); the only mode so far.
    #[arg(long, required = true)]
    quick: bool,
    /// Work folder (resumable: scans and graphs already there are kept).
    #[arg(long, default_value = "out/reproduce-quick")]
    out: PathBuf,
    /// Simulate every S-th frame.
    #[arg(long, default_value_t = 10)]
    stride: usize,
    /// Training epochs.
    #[arg(long)]
    epochs: Option<usize>,
    /// Seed of worlds, pairs and training.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Worker threads (0: all cores).
    #[arg(long, default_value_t = 0)]
    jobs: usize,
}

/// Runs the command.
pub fn run(args: Args) -> anyhow::Result<()> {
    let mut config = ReproduceConfig::quick(&args.out);
    config.stride = args.stride;
    config.seed = args.seed;
    config.jobs = args.jobs;
    if let Some(epochs) = args.epochs {
        config.training.epochs = epochs;
    }
    let bars = StageBars::default();
    let report = reproduce::<Autodiff<CpuBackend>>(&config, &Default::default(), &|s, d, t| {
        bars.update(s, d, t)
    });
    bars.finish();
    print!("{}", report?.to_markdown());
    println!("report: {}", args.out.join("report.md").display());
    Ok(())
}
