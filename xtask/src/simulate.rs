//! `cargo xtask simulate`: a synthetic SemanticKITTI sequence along a KITTI trajectory.

use crate::progress::bar;
use anyhow::{Context, bail};
use semsim::{
    LidarConfig, Phenomenon, SequenceOptions, Trajectory, TrajectorySource, WorldConfig,
    simulate_sequence,
};
use std::ops::Range;
use std::path::PathBuf;

/// Flags of `cargo xtask simulate`.
#[derive(clap::Args)]
pub struct Args {
    /// Sequence, e.g. `00` (its KITTI poses, or a generated loop).
    #[arg(long)]
    sequence: String,
    /// Dataset root to write; the sequence goes to `OUT/sequences/NN`.
    #[arg(long)]
    out: PathBuf,
    /// Simulate every S-th frame.
    #[arg(long, default_value_t = 1)]
    stride: usize,
    /// Frames to consider, `A..B` (end exclusive), before the stride.
    #[arg(long, value_parser = parse_range)]
    frames: Option<Range<usize>>,
    /// Seed of the world and the sensor noise (give each sequence its own, so that no two
    /// sequences share a place).
    #[arg(long, alias = "world-seed", default_value_t = 0)]
    seed: u64,
    /// The phenomena of real scans to model: `all`, `none`, or a comma-separated list of
    /// motion-distortion, body-motion, ray-drop, remission, porous-vegetation,
    /// parked-turnover, repetition, terrain.
    #[arg(long, default_value = "all")]
    phenomena: String,
    /// Sensor: `hdl64`, `hdl32`, `vlp16`, `os1-64`, or a JSON file of `semsim::LidarConfig`.
    #[arg(long, default_value = "hdl64")]
    lidar: String,
    /// Also write RangeNet++-like predicted labels to `predictions/`.
    #[arg(long)]
    predicted_labels: bool,
    /// Trajectory: `kitti` (the ground truth in `--kitti`), `generated` (a built-in loop),
    /// or `auto` (kitti when its poses are there).
    #[arg(long, default_value = "auto")]
    trajectory: String,
    /// Folder with KITTI `poses/NN.txt` and `calib/NN.txt` (default: `../shared/kitti`, or
    /// `$SEMLOOP_SHARED/kitti`).
    #[arg(long)]
    kitti: Option<PathBuf>,
    /// Worker threads (0: all cores).
    #[arg(long, default_value_t = 0)]
    jobs: usize,
}

/// Parses `A..B`.
fn parse_range(text: &str) -> Result<Range<usize>, String> {
    let (a, b) = text
        .split_once("..")
        .ok_or_else(|| format!("`{text}` is not A..B"))?;
    let a: usize = a.trim().parse().map_err(|e| format!("`{a}`: {e}"))?;
    let b: usize = b.trim().parse().map_err(|e| format!("`{b}`: {e}"))?;
    if b <= a {
        return Err(format!("empty range {a}..{b}"));
    }
    Ok(a..b)
}

/// Runs the command.
pub fn run(args: Args) -> anyhow::Result<()> {
    let lidar = LidarConfig::from_name_or_file(&args.lidar)
        .with_context(|| format!("--lidar {}", args.lidar))?;
    let kitti = args
        .kitti
        .clone()
        .unwrap_or_else(|| semgraph::shared::shared_dir().join("kitti"));
    let has_kitti = kitti
        .join("poses")
        .join(format!("{}.txt", args.sequence))
        .is_file();
    let source = match args.trajectory.as_str() {
        "kitti" => TrajectorySource::Kitti(kitti),
        "generated" => TrajectorySource::Generated,
        "auto" if has_kitti => TrajectorySource::Kitti(kitti),
        "auto" => {
            eprintln!(
                "no KITTI poses for {} in {}: using a generated loop",
                args.sequence,
                kitti.display()
            );
            TrajectorySource::Generated
        }
        other => bail!("--trajectory {other}: expected kitti, generated or auto"),
    };
    let trajectory = Trajectory::load(&source, &args.sequence)?;
    let mut options = SequenceOptions {
        stride: args.stride.max(1),
        frames: args.frames.clone(),
        world: WorldConfig {
            seed: args.seed,
            ..WorldConfig::default()
        },
        lidar,
        predicted_labels: args.predicted_labels,
        jobs: args.jobs,
        ..SequenceOptions::new(&args.out, &args.sequence)
    };
    let phenomena = Phenomenon::parse_list(&args.phenomena)
        .map_err(|e| anyhow::anyhow!("--phenomena {}: {e}", args.phenomena))?;
    options.set_phenomena(&phenomena);
    let frames = options.frame_list(trajectory.len());
    if frames.is_empty() {
        bail!(
            "no frames to simulate: {} has {} poses",
            trajectory.name,
            trajectory.len()
        );
    }
    let progress = bar(frames.len(), &format!("simulate {}", args.sequence));
    let start = std::time::Instant::now();
    let report = simulate_sequence(&trajectory, &options, &|_| progress.inc(1))?;
    progress.finish_and_clear();
    let secs = start.elapsed().as_secs_f64();
    println!(
        "{}: {} scans written ({} points each on average), {} already present, {:.1} scans/s -> {}",
        trajectory.name,
        report.written,
        report.points / report.written.max(1),
        report.skipped,
        report.written as f64 / secs.max(1e-9),
        args.out.join("sequences").join(&args.sequence).display()
    );
    Ok(())
}
