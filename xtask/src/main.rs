//! `cargo xtask`: the semloop command line. It parses flags and dispatches; the work lives in
//! the library crates.

mod bench;
mod device_arg;
mod evaluate;
mod flag_values;
mod graphs;
mod kitti360;
mod model_arg;
mod odometry;
mod pairs;
mod progress;
mod registration_args;
mod render;
mod reproduce;
mod scan_stats;
mod score;
mod sequence_args;
mod simulate;
mod slam;
mod train;

use clap::{Parser, Subcommand};

/// The semloop command line.
#[derive(Parser)]
#[command(
    name = "cargo xtask",
    version,
    about = "semloop: semantic-graph LiDAR loop closure"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Build one semantic graph (JSON) per scan of a sequence.
    Graphs(graphs::Args),
    /// Label evaluation pairs of a sequence (a published list, or a generated one).
    Pairs(pairs::Args),
    /// Simulate a SemanticKITTI-layout sequence along a KITTI (or generated) trajectory.
    Simulate(simulate::Args),
    /// KITTI-360: simulate a drive in its layout, or write a drive as a SemanticKITTI-layout
    /// sequence with labels recovered from its annotated windows.
    Kitti360(kitti360::Args),
    /// Run the main job: simulate, build graphs and pairs, train, evaluate, report.
    Reproduce(reproduce::Args),
    /// Draw a bird's-eye PNG of a labelled scan in the SemanticKITTI colours.
    Render(render::Args),
    /// What a sequence's labelled scans are made of, frame by frame (JSON): to compare
    /// simulated scans with real ones.
    ScanStats(scan_stats::Args),
    /// Score graph pairs with a checkpoint of the paper's model or SGPR.
    Score(score::Args),
    /// Scan-to-map odometry of a sequence (semantic, or F-LOAM-like with --no-semantics).
    Odometry(odometry::Args),
    /// Odometry, loop closure with the paper's network and pose-graph optimisation.
    Slam(slam::Args),
    /// Score a pair list with a checkpoint or Scan Context / ISC: scores.csv and metrics.json.
    Evaluate(evaluate::Args),
    /// Train a model (the paper's, SGPR, an ablation) with the published recipe.
    Train(train::Args),
    /// Measure the performance figures (training, encoding, comparisons, graphs, simulation,
    /// memory) on this machine.
    Bench(bench::Args),
    /// One figure of `bench`, measured in a child process.
    #[command(hide = true)]
    BenchRow(bench::RowArgs),
}

fn main() -> anyhow::Result<()> {
    match Cli::parse().command {
        Command::Graphs(args) => graphs::run(args),
        Command::Pairs(args) => pairs::run(args),
        Command::Simulate(args) => simulate::run(args),
        Command::Kitti360(args) => kitti360::run(args),
        Command::Render(args) => render::run(args),
        Command::ScanStats(args) => scan_stats::run(args),
        Command::Reproduce(args) => reproduce::run(args),
        Command::Score(args) => score::run(args),
        Command::Odometry(args) => odometry::run(args),
        Command::Slam(args) => slam::run(args),
        Command::Evaluate(args) => evaluate::run(args),
        Command::Train(args) => train::run(args),
        Command::Bench(args) => bench::run(args),
        Command::BenchRow(args) => bench::run_row(args),
    }
}
