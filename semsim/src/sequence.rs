//! Writing a whole simulated sequence in the SemanticKITTI layout: in parallel, resumable.

use crate::Result;
use crate::body::BodyMotion;
use crate::frames::FrameSimulator;
use crate::labels_noise::{PredictionConfig, predict_labels};
use crate::lidar::LidarConfig;
use crate::noise::mix;
use crate::phenomena::Phenomenon;
use crate::trajectory::Trajectory;
use crate::world::WorldConfig;
use semgraph::Scan;
use semgraph::batch::for_each_frame;
use semgraph::calib::write_calib;
use semgraph::dataset::SequenceDir;
use semgraph::labels::{read_labels, write_labels};
use semgraph::poses::write_poses;
use std::ops::Range;
use std::path::PathBuf;

/// Name of the file that records the settings a folder was simulated with.
pub(crate) const SETTINGS_FILE: &str = "semsim.json";

/// Name of the folder of predicted labels inside a sequence.
pub const PREDICTIONS_DIR: &str = "predictions";

/// Options of [`simulate_sequence`].
#[derive(Clone, Debug, PartialEq)]
pub struct SequenceOptions {
    /// Dataset root: the sequence goes to `out/sequences/NN`.
    pub out: PathBuf,
    /// Sequence name, e.g. `00`.
    pub sequence: String,
    /// Simulate every `stride`-th frame.
    pub stride: usize,
    /// Frames to consider (before the stride); `None`: all.
    pub frames: Option<Range<usize>>,
    /// The world's options (its seed also drives the sensor noise).
    pub world: WorldConfig,
    /// The sensor.
    pub lidar: LidarConfig,
    /// The body motion of the car carrying the sensor.
    pub body_motion: BodyMotion,
    /// Also write predicted labels to `predictions/` (see [`predict_labels`]).
    pub predicted_labels: bool,
    /// Worker threads (0: all cores).
    pub jobs: usize,
}

impl SequenceOptions {
    /// Default options for `sequence` into `out`: HDL-64E, every frame, seed 0, every
    /// phenomenon on.
    pub fn new(out: impl Into<PathBuf>, sequence: &str) -> SequenceOptions {
        SequenceOptions {
            out: out.into(),
            sequence: sequence.into(),
            stride: 1,
            frames: None,
            world: WorldConfig::default(),
            lidar: LidarConfig::hdl64(),
            body_motion: BodyMotion::default(),
            predicted_labels: false,
            jobs: 0,
        }
    }

    /// The frames that will be simulated for a trajectory of `len` poses.
    pub fn frame_list(&self, len: usize) -> Vec<usize> {
        let range = self.frames.clone().unwrap_or(0..len);
        (range.start..range.end.min(len))
            .step_by(self.stride.max(1))
            .collect()
    }
}

/// What [`simulate_sequence`] did.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct SequenceReport {
    /// Scans written by this run.
    pub written: usize,
    /// Scans skipped because their files already existed.
    pub skipped: usize,
    /// Points written, over the scans written.
    pub points: usize,
}

/// The settings a sequence folder was simulated with (`semsim.json`): which phenomena
/// were on, and every parameter (the doc comments of the structs name their sources).
#[derive(serde::Serialize)]
pub(crate) struct Provenance {
    trajectory: String,
    /// Each phenomenon and whether it was on.
    phenomena: std::collections::BTreeMap<String, bool>,
    /// Where a scan's timestamp (its pose in `poses.txt`) falls in its sweep.
    scan_timestamp: String,
    world: WorldConfig,
    lidar: LidarConfig,
    body_motion: BodyMotion,
}

impl Provenance {
    /// The settings of a simulation of `trajectory` with `options`.
    pub(crate) fn of(trajectory: &Trajectory, options: &SequenceOptions) -> Provenance {
        let timestamp = options.lidar.motion_distortion.timestamp.name();
        Provenance {
            trajectory: trajectory.name.clone(),
            phenomena: Phenomenon::ALL
                .iter()
                .map(|p| (p.name().to_owned(), options.phenomenon(*p)))
                .collect(),
            scan_timestamp: format!("{timestamp} of the sweep"),
            world: options.world.clone(),
            lidar: options.lidar.clone(),
            body_motion: options.body_motion.clone(),
        }
    }
}

/// Simulates the frames of `trajectory` chosen by `options` and writes them with
/// `poses.txt` and `calib.txt`, and the settings in `semsim.json`.
///
/// `poses.txt` holds, for every frame of the trajectory, the camera-frame pose of the
/// sensor at the scan's timestamp: the trajectory's own pose, moved by the body's motion
/// when that is on. Scans are not deskewed (as KITTI's).
///
/// Frames whose `.bin` and `.label` (and, when asked, predicted `.label`) exist are
/// skipped: files are written atomically, so a run that was stopped resumes where it was.
/// A folder simulated with other settings is refused, and so is one another run is writing
/// into (its lock, [`semgraph::lock_output`]). `progress` is called once per frame.
///
/// # Errors
/// [`crate::Error::Data`] ([`semgraph::Error::OtherSettings`]) when the folder holds a sequence
/// simulated with other settings, or the sequence name is not one folder
/// ([`semgraph::dataset::check_sequence_name`]); [`crate::Error::Config`] when the options are
/// invalid; [`crate::Error::Data`] or [`semgraph::Error::Io`] when a file cannot be written.
pub fn simulate_sequence(
    trajectory: &Trajectory,
    options: &SequenceOptions,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<SequenceReport> {
    semgraph::dataset::check_sequence_name(&options.sequence)?;
    let simulator = FrameSimulator::new(trajectory, options)?;
    let dir = SequenceDir::new(&options.out, &options.sequence);
    let _lock = semgraph::lock_output(&dir.root)?;
    check_or_record_settings(&dir, trajectory, options)?;
    let sensor_poses: Vec<_> = (0..simulator.len())
        .map(|k| simulator.sensor_pose(k))
        .collect();
    write_poses(
        &dir.poses(),
        &semgraph::calib::camera_poses(&sensor_poses, &trajectory.tr),
    )?;
    write_calib(&dir.calib(), &trajectory.tr)?;

    let predictions = options
        .predicted_labels
        .then(|| dir.clone().with_labels_dir(PREDICTIONS_DIR));
    let frames = options.frame_list(trajectory.len());
    let tally = for_each_frame(&frames, options.jobs, progress, |frame| {
        simulate_frame(&simulator, options, &dir, &predictions, frame)
    })?;
    Ok(SequenceReport {
        written: tally.done,
        skipped: tally.skipped,
        points: tally.sum,
    })
}

/// Checks that the sequence folder of `options` was simulated from `trajectory` with these
/// settings (its `semsim.json`, recorded there when absent), without simulating anything:
/// for a run that reuses what it derived from a folder whose scans it has deleted.
///
/// # Errors
/// [`crate::Error::Data`] ([`semgraph::Error::OtherSettings`], naming the first setting that
/// differs) when the folder was simulated otherwise; [`crate::Error::Data`] when the record
/// cannot be read or written.
pub fn check_sequence_settings(trajectory: &Trajectory, options: &SequenceOptions) -> Result<()> {
    semgraph::dataset::check_sequence_name(&options.sequence)?;
    let dir = SequenceDir::new(&options.out, &options.sequence);
    check_or_record_settings(&dir, trajectory, options)
}

/// Checks `dir`'s `semsim.json` against the settings of simulating `trajectory` with
/// `options`, or records them there when it has none.
fn check_or_record_settings(
    dir: &SequenceDir,
    trajectory: &Trajectory,
    options: &SequenceOptions,
) -> Result<()> {
    semgraph::settings::check_or_record(
        &dir.root.join(SETTINGS_FILE),
        &Provenance::of(trajectory, options),
    )?;
    Ok(())
}

/// The seed of the per-point corruption of a frame's predicted labels.
fn prediction_seed(seed: u64, frame: usize) -> u64 {
    mix(mix(seed ^ 0x9e3d) ^ frame as u64)
}

/// Simulates and writes one frame; `None` when it was already there.
fn simulate_frame(
    simulator: &FrameSimulator,
    options: &SequenceOptions,
    dir: &SequenceDir,
    predictions: &Option<SequenceDir>,
    frame: usize,
) -> Result<Option<usize>> {
    let (bin, label) = (dir.velodyne(frame), dir.labels(frame));
    let pred_path = predictions.as_ref().map(|p| p.labels(frame));
    let pred_missing = pred_path.as_ref().is_some_and(|p| !p.exists());
    let seed = options.world.seed;
    let prediction = PredictionConfig {
        seed: prediction_seed(seed, frame),
        ..PredictionConfig::default()
    };
    if bin.exists() && label.exists() {
        if let (true, Some(path)) = (pred_missing, &pred_path) {
            let scan = Scan::read(&bin)?;
            let labels = read_labels(&label)?;
            write_labels(path, &predict_labels(&scan.xyz, &labels, &prediction))?;
        }
        return Ok(None);
    }
    let sim = simulator.scan(frame);
    if let Some(path) = &pred_path {
        write_labels(
            path,
            &predict_labels(&sim.scan.xyz, &sim.labels, &prediction),
        )?;
    }
    // Labels first, scan last: a frame counts as done once its .bin exists beside them.
    write_labels(&label, &sim.labels)?;
    sim.scan.write(&bin)?;
    Ok(Some(sim.scan.len()))
}
