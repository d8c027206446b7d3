//! Flags shared by the odometry and SLAM commands: where the scans come from (a dataset
//! folder or the simulator), frames, labels, sensor, semantics.

use crate::flag_values::{check_frames_within, frame_range, sequence_name};
use crate::simulate::{load_trajectory, set_phenomena};
use anyhow::{Context, bail};
use semgraph::ClassMap;
use semgraph::dataset::SequenceDir;
use semreg::{
    BeamLayout, ClassPolicy, DatasetScans, Deskew, OdometryConfig, ScanSource, SemanticConfig,
};
use semsim::{LidarConfig, SequenceOptions, WorldConfig};
use std::ops::Range;
use std::path::{Path, PathBuf};
use xtask::pipeline::{GroundTruth, SimulatedScans};

/// `(--dataset DIR | --simulate [--kitti DIR]) --sequence NN [--frames A..B] ...`.
#[derive(clap::Args)]
pub struct RegistrationArgs {
    /// Dataset root (the folder holding `sequences/`).
    #[arg(
        long,
        required_unless_present = "simulate",
        conflicts_with = "simulate"
    )]
    pub dataset: Option<PathBuf>,
    /// Sequence, e.g. `08`.
    #[arg(long, value_parser = sequence_name)]
    pub sequence: String,
    /// Simulate each scan when it is needed, as `cargo xtask simulate` would write it,
    /// instead of reading a dataset (nothing is written: a whole sequence needs no disk).
    #[arg(long)]
    pub simulate: bool,
    /// With `--simulate`: `kitti`, `generated` or `auto` (as `simulate --trajectory`).
    #[arg(long, default_value = "auto", requires = "simulate")]
    pub trajectory: String,
    /// With `--simulate`: folder with KITTI `poses/NN.txt` and `calib/NN.txt` (default:
    /// `../shared/kitti`, or `$SEMLOOP_SHARED/kitti`).
    #[arg(long, requires = "simulate")]
    pub kitti: Option<PathBuf>,
    /// With `--simulate`: seed of the world and the sensor noise (as `simulate --seed`).
    #[arg(long, default_value_t = 0, requires = "simulate")]
    pub sim_seed: u64,
    /// With `--simulate`: the phenomena to model (as `simulate --phenomena`).
    #[arg(long, default_value = "all", requires = "simulate")]
    pub phenomena: String,
    /// Frames to process, `A..B` (end exclusive), within the sequence, at least two;
    /// default all.
    #[arg(long, value_parser = frame_range)]
    pub frames: Option<Range<usize>>,
    /// Label folder inside the sequence (`labels`, or e.g. `predictions`); the simulator
    /// gives ground-truth labels.
    #[arg(long, default_value = "labels")]
    pub labels_dir: String,
    /// Sensor whose beam elevations give the rings (and which `--simulate` simulates):
    /// `hdl64`, `hdl32`, `vlp16`, `os1-64`, a JSON file of `semsim::LidarConfig`, or
    /// `floam-hdl64` (F-LOAM's HDL-64E model; simulated as `hdl64`).
    #[arg(long, default_value = "hdl64")]
    pub lidar: String,
    /// The F-LOAM-like variant: no class removal, no same-label matching, no class weights.
    #[arg(long)]
    pub no_semantics: bool,
    /// Classes the semantic variant keeps although the paper removes them (e.g. `car`), to
    /// measure what removing them costs; moving classes are always removed.
    #[arg(long, value_delimiter = ',', conflicts_with = "no_semantics")]
    pub keep_classes: Vec<String>,
    /// Register the scans as measured, without moving each point to the scan's timestamp
    /// along the last frame's motion (deskewing is on by default).
    #[arg(long)]
    pub no_deskew: bool,
}

/// The scans to process and the ground truth to score them against.
pub struct Input {
    /// The scans, in frame order.
    pub scans: Box<dyn ScanSource>,
    /// Calibration and (when known) the ground-truth poses of the processed frames.
    pub truth: GroundTruth,
}

impl RegistrationArgs {
    /// The odometry configuration for the chosen sensor.
    pub fn odometry_config(&self) -> anyhow::Result<OdometryConfig> {
        let beams = if self.lidar == "floam-hdl64" {
            BeamLayout::hdl64()
        } else {
            BeamLayout::new(self.lidar_config()?.elevations_deg)?
        };
        Ok(OdometryConfig {
            beams,
            deskew: if self.no_deskew {
                Deskew::Off
            } else {
                Deskew::ConstantVelocity
            },
            ..OdometryConfig::default()
        })
    }

    fn lidar_config(&self) -> anyhow::Result<LidarConfig> {
        let name = if self.lidar == "floam-hdl64" {
            "hdl64"
        } else {
            &self.lidar
        };
        LidarConfig::from_name_or_file(name).with_context(|| format!("--lidar {}", self.lidar))
    }

    /// The class policy: the paper's semantics (less the `--keep-classes`), or none with
    /// `--no-semantics`.
    pub fn policy(&self) -> anyhow::Result<ClassPolicy> {
        if self.no_semantics {
            return Ok(ClassPolicy::geometric());
        }
        let mut semantics = SemanticConfig::default();
        if let Some(name) = self
            .keep_classes
            .iter()
            .find(|c| !semantics.removed.contains(c))
        {
            bail!(
                "--keep-classes {name}: not a removed class (the removed ones: {})",
                semantics.removed.join(", ")
            );
        }
        semantics.removed.retain(|c| !self.keep_classes.contains(c));
        Ok(ClassPolicy::semantic(
            &ClassMap::semantic_kitti(),
            &semantics,
        )?)
    }

    /// The scans (from the dataset, or simulated) and their ground truth. `need_labels`:
    /// every dataset frame must have a label file.
    ///
    /// # Errors
    /// `--frames` past the data, fewer than two frames to register (a trajectory of one
    /// pose has no ATE), and the readers' errors.
    pub fn input(&self, need_labels: bool) -> anyhow::Result<Input> {
        let input = match &self.dataset {
            Some(dataset) => self.dataset_input(dataset, need_labels)?,
            None => self.simulated()?,
        };
        let frames = input.scans.frames().len();
        if frames < 2 {
            let what = match &self.frames {
                Some(r) => format!("--frames {}..{}", r.start, r.end),
                None => format!("sequence {}", self.sequence),
            };
            bail!("{what}: {frames} frame to register; a trajectory needs at least 2");
        }
        Ok(input)
    }

    /// The scans of `--dataset` and their ground truth.
    fn dataset_input(&self, dataset: &Path, need_labels: bool) -> anyhow::Result<Input> {
        let sequence = SequenceDir::new(dataset, &self.sequence).with_labels_dir(&self.labels_dir);
        let available = sequence.frames()?.last().map_or(0, |f| f + 1);
        let velodyne = sequence.root.join("velodyne").display().to_string();
        check_frames_within(&self.frames, available, &velodyne)?;
        let scans = DatasetScans::new(sequence.clone(), self.frames.clone(), need_labels)?;
        let truth = GroundTruth::of_dataset(&sequence, scans.frames())?;
        Ok(Input {
            scans: Box::new(scans),
            truth,
        })
    }

    fn simulated(&self) -> anyhow::Result<Input> {
        if self.labels_dir != "labels" {
            bail!(
                "--labels-dir {}: the simulator gives ground-truth labels only",
                self.labels_dir
            );
        }
        let trajectory = load_trajectory(&self.trajectory, self.kitti.clone(), &self.sequence)?;
        check_frames_within(&self.frames, trajectory.len(), &trajectory.name)?;
        let mut options = SequenceOptions {
            frames: self.frames.clone(),
            world: WorldConfig {
                seed: self.sim_seed,
                ..WorldConfig::default()
            },
            lidar: self.lidar_config()?,
            ..SequenceOptions::new("", &self.sequence)
        };
        set_phenomena(&mut options, &self.phenomena)?;
        let scans = SimulatedScans::new(&trajectory, &options)?;
        let truth = scans.ground_truth().clone();
        Ok(Input {
            scans: Box::new(scans),
            truth,
        })
    }
}
