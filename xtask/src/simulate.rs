//! `cargo xtask simulate`: a synthetic SemanticKITTI sequence along a KITTI trajectory.

use crate::flag_values::{at_least_one, check_frames_within, frame_range, sequence_name};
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
    /// Dataset root to write; the sequence goes to `OUT/sequences/NN`.
    #[arg(long)]
    out: PathBuf,
    /// Also write RangeNet++-like predicted labels to `predictions/`.
    #[arg(long)]
    predicted_labels: bool,
    #[command(flatten)]
    simulation: SimulationArgs,
}

/// What to simulate: the trajectory, its frames, the world and the sensor (the flags
/// `simulate` and `kitti360 simulate` share).
#[derive(clap::Args)]
pub struct SimulationArgs {
    /// Sequence, e.g. `00` (its KITTI poses, or a generated loop).
    #[arg(long, value_parser = sequence_name)]
    pub sequence: String,
    /// Simulate every S-th frame.
    #[arg(long, default_value_t = 1, value_parser = at_least_one)]
    stride: usize,
    /// Frames to consider, `A..B` (end exclusive), before the stride; within the
    /// trajectory.
    #[arg(long, value_parser = frame_range)]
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

impl SimulationArgs {
    /// The trajectory and the options of simulating its chosen frames into `out`, with the
    /// frames they choose (at least one).
    ///
    /// # Errors
    /// An unknown sensor or phenomenon, a missing trajectory, a frame range outside it, or
    /// no frame to simulate.
    pub fn options(
        &self,
        out: &std::path::Path,
    ) -> anyhow::Result<(Trajectory, SequenceOptions, Vec<usize>)> {
        let lidar = LidarConfig::from_name_or_file(&self.lidar)
            .with_context(|| format!("--lidar {}", self.lidar))?;
        let trajectory = load_trajectory(&self.trajectory, self.kitti.clone(), &self.sequence)?;
        check_frames_within(&self.frames, trajectory.len(), &trajectory.name)?;
        let mut options = SequenceOptions {
            stride: self.stride,
            frames: self.frames.clone(),
            world: WorldConfig {
                seed: self.seed,
                ..WorldConfig::default()
            },
            lidar,
            jobs: self.jobs,
            ..SequenceOptions::new(out, &self.sequence)
        };
        set_phenomena(&mut options, &self.phenomena)?;
        let frames = options.frame_list(trajectory.len());
        if frames.is_empty() {
            bail!(
                "no frames to simulate: {} has {} poses",
                trajectory.name,
                trajectory.len()
            );
        }
        Ok((trajectory, options, frames))
    }
}

/// The trajectory of `sequence`: `kitti` (the ground truth in `kitti`, default
/// `../shared/kitti`), `generated` (a built-in drive), or `auto` (kitti when its poses are
/// there).
pub fn load_trajectory(
    choice: &str,
    kitti: Option<PathBuf>,
    sequence: &str,
) -> anyhow::Result<Trajectory> {
    let kitti = kitti.unwrap_or_else(|| semgraph::shared::shared_dir().join("kitti"));
    let has_kitti = kitti
        .join("poses")
        .join(format!("{sequence}.txt"))
        .is_file();
    let source = match choice {
        "kitti" => TrajectorySource::Kitti(kitti),
        "generated" => TrajectorySource::Generated,
        "auto" if has_kitti => TrajectorySource::Kitti(kitti),
        "auto" => {
            eprintln!(
                "no KITTI poses for {sequence} in {}: using a generated loop",
                kitti.display()
            );
            TrajectorySource::Generated
        }
        other => bail!("--trajectory {other}: expected kitti, generated or auto"),
    };
    Ok(Trajectory::load(&source, sequence)?)
}

/// Switches on the phenomena of `list` (`all`, `none`, or names) and off the others.
pub fn set_phenomena(options: &mut SequenceOptions, list: &str) -> anyhow::Result<()> {
    let phenomena =
        Phenomenon::parse_list(list).map_err(|e| anyhow::anyhow!("--phenomena {list}: {e}"))?;
    options.set_phenomena(&phenomena);
    Ok(())
}

/// Runs the command.
pub fn run(args: Args) -> anyhow::Result<()> {
    let (trajectory, mut options, frames) = args.simulation.options(&args.out)?;
    options.predicted_labels = args.predicted_labels;
    let sequence = &args.simulation.sequence;
    let progress = bar(frames.len(), &format!("simulate {sequence}"));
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
        args.out.join("sequences").join(sequence).display()
    );
    Ok(())
}
