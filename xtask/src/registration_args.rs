//! Flags shared by the odometry and SLAM commands: frames, labels, sensor, semantics.

use crate::sequence_args::SequenceArgs;
use anyhow::Context;
use semgraph::ClassMap;
use semreg::{BeamLayout, ClassPolicy, OdometryConfig, SemanticConfig};
use std::ops::Range;

/// `--dataset DIR --sequence NN [--frames A..B] [--labels-dir D] [--lidar L] [--no-semantics]`.
#[derive(clap::Args)]
pub struct RegistrationArgs {
    #[command(flatten)]
    pub input: SequenceArgs,
    /// Frames to process, `A..B` (end exclusive); default all.
    #[arg(long, value_parser = crate::simulate::parse_range)]
    pub frames: Option<Range<usize>>,
    /// Label folder inside the sequence (`labels`, or e.g. `predictions`).
    #[arg(long, default_value = "labels")]
    pub labels_dir: String,
    /// Sensor whose beam elevations give the rings: `hdl64`, `hdl32`, `vlp16`, `os1-64`, a
    /// JSON file of `semsim::LidarConfig`, or `floam-hdl64` (F-LOAM's HDL-64E model).
    #[arg(long, default_value = "hdl64")]
    pub lidar: String,
    /// The F-LOAM-like variant: no class removal, no same-label matching, no class weights.
    #[arg(long)]
    pub no_semantics: bool,
}

impl RegistrationArgs {
    /// The odometry configuration for the chosen sensor.
    pub fn odometry_config(&self) -> anyhow::Result<OdometryConfig> {
        let beams = if self.lidar == "floam-hdl64" {
            BeamLayout::hdl64()
        } else {
            let lidar = semsim::LidarConfig::from_name_or_file(&self.lidar)
                .with_context(|| format!("--lidar {}", self.lidar))?;
            BeamLayout::new(lidar.elevations_deg)?
        };
        Ok(OdometryConfig {
            beams,
            ..OdometryConfig::default()
        })
    }

    /// The class policy: the paper's semantics, or none with `--no-semantics`.
    pub fn policy(&self) -> anyhow::Result<ClassPolicy> {
        Ok(if self.no_semantics {
            ClassPolicy::geometric()
        } else {
            ClassPolicy::semantic(&ClassMap::semantic_kitti(), &SemanticConfig::default())?
        })
    }

    /// The sequence folder.
    pub fn sequence(&self) -> semgraph::dataset::SequenceDir {
        self.input.dir().with_labels_dir(&self.labels_dir)
    }
}
