//! `cargo xtask reproduce`: simulate, build graphs and pairs, train, evaluate, report.

use crate::progress::bar;
use burn::backend::Autodiff;
use indicatif::ProgressBar;
use semeval::reproduce::{ReproduceConfig, reproduce};
use semgat::CpuBackend;
use std::path::PathBuf;
use std::sync::Mutex;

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
    // One bar per stage, replaced when the stage changes.
    let current: Mutex<Option<(String, ProgressBar)>> = Mutex::new(None);
    let progress = |stage: &str, done: usize, total: usize| {
        let Ok(mut current) = current.lock() else {
            return;
        };
        if current.as_ref().is_none_or(|(s, _)| s != stage) {
            if let Some((_, old)) = current.take() {
                old.finish_and_clear();
            }
            *current = Some((stage.to_string(), bar(total, stage)));
        }
        if let Some((_, b)) = current.as_ref() {
            b.set_position(done as u64);
        }
    };
    let report = reproduce::<Autodiff<CpuBackend>>(&config, &Default::default(), &progress)?;
    if let Ok(mut current) = current.lock()
        && let Some((_, b)) = current.take()
    {
        b.finish_and_clear();
    }
    print!("{}", report.to_markdown());
    println!("report: {}", args.out.join("report.md").display());
    Ok(())
}
