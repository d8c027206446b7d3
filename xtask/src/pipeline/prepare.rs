//! Stage 1 of a reproduction run, per sequence: simulate it (generated or `--kitti` runs),
//! or write a KITTI-360 drive (simulated or real) as a SemanticKITTI-layout sequence, label
//! its pairs (for a test sequence also SSC's pairs, and every frame for the retrieval
//! run), build every graph set the tables need, score Scan Context, ISC and Semantic Scan
//! Context on the scans, then delete the simulated scans. A sequence marked done is not
//! touched again.

use super::Progress;
use super::config::{DataSource, ReproduceConfig, kitti360_frames};
use super::descriptors::score_descriptors;
use super::graph_sets::{GraphJob, GraphSet};
use anyhow::Context;
use semeval::{check_classes, pair_frames};
use semgraph::dataset::SequenceDir;
use semgraph::kitti360::{Drive, RecoveryConfig, WindowKind, drive_name, export_sequence};
use semgraph::math::Iso3;
use semgraph::pairs::{
    PairGeneration, PairSet, generate_frame_pairs, sequence_pairs, write_labelled_pairs,
};
use semsim::{
    Kitti360Options, PREDICTIONS_DIR, SequenceOptions, Trajectory, TrajectorySource,
    check_sequence_settings, simulate_kitti360, simulate_sequence,
};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

/// What a sequence is used for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// Training or validation: the graphs models train on.
    Train,
    /// Test: every graph set and the Scan Context / ISC scores.
    Test,
}

/// A sequence ready for the protocol.
#[derive(Clone, Debug)]
pub struct PreparedSequence {
    /// The sequence name.
    pub name: String,
    /// Its labelled pairs (also in `OUT/pairs/NN.txt`).
    pub pairs: PairSet,
    /// Where the pairs came from, for messages.
    pub source: String,
    /// A test sequence's pairs under SSC's protocol (also in `OUT/pairs/ssc/NN.txt`);
    /// `None` for a training sequence.
    pub ssc_pairs: Option<PairSet>,
    /// The frames scored: every frame of a test sequence (its retrieval run), the frames
    /// the pairs use for a training one; each has a graph in every set of its role.
    pub frames: Vec<usize>,
}

/// The world seed of sequence `name` in a run seeded with `seed`: every generated sequence
/// is a world of its own, so no place is shared between training and test.
pub fn world_seed(seed: u64, name: &str) -> u64 {
    // FNV-1a over the name, mixed with the run's seed.
    let mut h = 0xcbf2_9ce4_8422_2325_u64 ^ seed.wrapping_mul(0x9e37_79b9_7f4a_7c15);
    for b in name.bytes() {
        h = (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
    }
    h
}

/// The sequence folder of `name`: in `OUT/dataset` when simulated, else the dataset's.
pub fn sequence_dir(config: &ReproduceConfig, name: &str) -> SequenceDir {
    match &config.source {
        DataSource::Dataset { root, .. } => SequenceDir::new(root, name),
        _ => SequenceDir::new(&config.out.join("dataset"), name),
    }
}

/// The published pair list of `name`, when the run reads a dataset that has one.
pub fn published_list(config: &ReproduceConfig, name: &str) -> Option<PathBuf> {
    match &config.source {
        DataSource::Dataset {
            pair_lists: Some(dir),
            ..
        } => Some(dir.join(format!("{name}.txt"))).filter(|p| p.is_file()),
        _ => None,
    }
}

/// The marker written once a sequence's graphs and descriptor scores are complete, listing
/// the frames prepared, one a line: a KITTI-360 run reads its frames back from it once the
/// exported scans are deleted (a run from before the true-loop protocols wrote `NN.done`;
/// its sequences are prepared again, reusing every file there is).
fn done_marker(config: &ReproduceConfig, name: &str) -> PathBuf {
    config.out.join("graphs").join(format!("{name}.prepared"))
}

/// Prepares sequence `name` for `role` (see the module documentation).
///
/// # Errors
/// Simulation, reading, graph and scoring errors naming their file; a pair list naming a
/// frame without a scan; a test sequence without revisits or non-revisits.
pub fn prepare_sequence(
    config: &ReproduceConfig,
    name: &str,
    role: Role,
    progress: Progress,
) -> anyhow::Result<PreparedSequence> {
    let dir = sequence_dir(config, name);
    let marker = done_marker(config, name);
    let done = marker.is_file();
    let stages = StageProgress::new(name, progress);
    let mut frames = match &config.source {
        DataSource::Dataset { .. } => dir.frames()?,
        DataSource::Kitti360 { root } => {
            if done {
                read_marker(&marker)?
            } else {
                write_kitti360_sequence(config, root.as_deref(), name, &stages)?;
                dir.frames()?
            }
        }
        source => {
            let trajectory = Trajectory::load(&trajectory_source(source), name)?;
            let options = simulation_options(config, name, role);
            let frames = options.frame_list(trajectory.len());
            if done {
                // The scans are gone, but what was derived from them must be of this world.
                check_sequence_settings(&trajectory, &options)?;
            } else {
                simulate_sequence(&trajectory, &options, &|_| {
                    stages.tick("simulate", frames.len())
                })?;
            }
            frames
        }
    };
    let poses = dir.camera_poses()?;
    let (pairs, source) = label_sequence(config, name, &poses, &frames)?;
    let ssc_pairs = match role {
        Role::Test => {
            check_classes(&source, pairs.positives(), pairs.negatives())?;
            Some(label_ssc(config, name, &poses, &frames)?)
        }
        Role::Train => {
            frames = pair_frames(&pairs.pairs);
            None
        }
    };
    let prepared = PreparedSequence {
        name: name.to_string(),
        pairs,
        source,
        ssc_pairs,
        frames,
    };
    let frames = &prepared.frames;
    if !done {
        stages.restart();
        let sets = GraphSet::needed(role == Role::Test, &config.source, config.budget.sweeps);
        GraphJob {
            sequence: &dir,
            predictions_dir: PREDICTIONS_DIR,
            name,
            graphs_root: &config.out.join("graphs"),
            sets: &sets,
            class_map: &config.source.class_map(),
            seed: config.seed,
            jobs: config.jobs,
        }
        .build(frames, &poses, &|_| stages.tick("graphs", frames.len()))?;
        if role == Role::Test {
            score_descriptors(config, &dir, &prepared, progress)?;
        }
        let list: String = frames.iter().map(|f| format!("{f}\n")).collect();
        semgraph::write_atomic(&marker, list.as_bytes())?;
        if config.source.is_simulated() {
            let mut folders: Vec<PathBuf> = ["velodyne", "labels", PREDICTIONS_DIR]
                .iter()
                .map(|folder| dir.root.join(folder))
                .collect();
            if let DataSource::Kitti360 { root: None } = config.source {
                let drive = Drive::new(&kitti360_root(config), &drive_name(name))?;
                folders.push(drive.scans_dir());
                folders.extend(WindowKind::ALL.map(|kind| drive.windows_dir(kind)));
            }
            for path in folders.iter().filter(|p| p.is_dir()) {
                std::fs::remove_dir_all(path)
                    .with_context(|| format!("deleting {}", path.display()))?;
            }
        }
    }
    Ok(prepared)
}

/// The progress of one sequence's stages: each tick is one more item of the stage.
struct StageProgress<'a> {
    name: &'a str,
    done: AtomicUsize,
    progress: Progress<'a>,
}

impl<'a> StageProgress<'a> {
    fn new(name: &'a str, progress: Progress<'a>) -> Self {
        StageProgress {
            name,
            done: AtomicUsize::new(0),
            progress,
        }
    }

    /// One more item of `stage`, of `total`.
    fn tick(&self, stage: &str, total: usize) {
        let done = self.done.fetch_add(1, Ordering::Relaxed) + 1;
        (self.progress)(&format!("{stage} {}", self.name), done, total);
    }

    /// Counts the next stage from zero.
    fn restart(&self) {
        self.done.store(0, Ordering::Relaxed);
    }
}

/// The frames a prepared sequence's marker lists.
fn read_marker(marker: &Path) -> anyhow::Result<Vec<usize>> {
    let text =
        std::fs::read_to_string(marker).with_context(|| format!("reading {}", marker.display()))?;
    text.lines()
        .map(|line| {
            line.trim()
                .parse()
                .with_context(|| format!("{}: `{line}` is not a frame", marker.display()))
        })
        .collect()
}

/// Where a KITTI-360 run simulates its drives: `OUT/kitti360`.
fn kitti360_root(config: &ReproduceConfig) -> PathBuf {
    config.out.join("kitti360")
}

/// Writes KITTI-360 drive `name` as the sequence `OUT/dataset/sequences/NN`, each scan's
/// labels recovered from the annotated windows. With no `root`, the drive is first
/// simulated into `OUT/kitti360` (resuming what is there) along a generated drive of its
/// KITTI-360 length, at the budget's stride, in a world of its own.
fn write_kitti360_sequence(
    config: &ReproduceConfig,
    root: Option<&Path>,
    name: &str,
    stages: &StageProgress,
) -> anyhow::Result<()> {
    let drive = drive_name(name);
    let root = match root {
        Some(root) => root.to_path_buf(),
        None => {
            let trajectory = match kitti360_frames(name) {
                Some(frames) => Trajectory::generated_frames(name, frames),
                None => Trajectory::generated(name),
            };
            let mut simulation = simulation_options(config, name, Role::Train);
            simulation.predicted_labels = false;
            let root = kitti360_root(config);
            let frames = simulation.frame_list(trajectory.len()).len();
            let options = Kitti360Options::new(&root, &drive, simulation);
            simulate_kitti360(&trajectory, &options, &|_| stages.tick("simulate", frames))?;
            root
        }
    };
    let drive = Drive::new(&root, &drive)?;
    let scans = drive.frames()?.len();
    stages.restart();
    export_sequence(
        &drive,
        &sequence_dir(config, name),
        &RecoveryConfig::default(),
        &|_| stages.tick("export", scans),
    )?;
    Ok(())
}

/// A test sequence's pairs under SSC's protocol over `frames`, drawn with the run's seed;
/// written to `OUT/pairs/ssc/NN.txt`.
fn label_ssc(
    config: &ReproduceConfig,
    name: &str,
    poses: &[Iso3],
    frames: &[usize],
) -> anyhow::Result<PairSet> {
    let source = format!("sequence {name} (SSC's pairs)");
    let generation = PairGeneration::ssc(config.seed);
    let pairs = generate_frame_pairs(&source, poses, frames, &generation)?;
    let path = config
        .out
        .join("pairs")
        .join("ssc")
        .join(format!("{name}.txt"));
    if !path.is_file() {
        write_labelled_pairs(
            &path,
            &pairs,
            &pairs.counts(generation.thresholds, Some(config.seed)),
        )?;
    }
    Ok(pairs)
}

/// The simulator's trajectory source of a simulated run.
pub(super) fn trajectory_source(source: &DataSource) -> TrajectorySource {
    match source {
        DataSource::Kitti(dir) => TrajectorySource::Kitti(dir.clone()),
        _ => TrajectorySource::Generated,
    }
}

/// How sequence `name` is simulated: the budget's stride, its own world, predicted labels
/// for test sequences.
pub fn simulation_options(config: &ReproduceConfig, name: &str, role: Role) -> SequenceOptions {
    let mut options = SequenceOptions::new(config.out.join("dataset"), name);
    options.stride = config.budget.stride;
    options.lidar = config.lidar.clone();
    options.world.seed = world_seed(config.seed, name);
    options.predicted_labels = role == Role::Test;
    options.jobs = config.jobs;
    options
}

/// The labelled pairs of a sequence: its published list when the run reads a dataset that
/// has one, else pairs generated over `frames` as SG_PR's lists are (every revisit pair,
/// each frame with itself included, and as many non-revisits). Written to
/// `OUT/pairs/NN.txt`.
fn label_sequence(
    config: &ReproduceConfig,
    name: &str,
    poses: &[Iso3],
    frames: &[usize],
) -> anyhow::Result<(PairSet, String)> {
    let list = published_list(config, name);
    let source = match &list {
        Some(list) => list.display().to_string(),
        None => format!("sequence {name} (generated pairs)"),
    };
    let generation = PairGeneration {
        seed: config.seed,
        ..PairGeneration::default()
    };
    let (pairs, counts) = sequence_pairs(list.as_deref(), poses, frames, &generation, &source)?;
    let path = config.out.join("pairs").join(format!("{name}.txt"));
    if !path.is_file() {
        write_labelled_pairs(&path, &pairs, &counts)?;
    }
    Ok((pairs, source))
}
