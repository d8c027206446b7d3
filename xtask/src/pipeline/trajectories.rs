//! The trajectory stage of a reproduction run, for the paper's odometry and loop-closure ATE
//! tables. Each sequence of the budget is driven from its first frame through three
//! systems, fed the same scans: the two the paper compares, the F-LOAM-like registration
//! (semantics off) with Intensity Scan Context as loop detector ("ISC-LOAM"), and the
//! semantic registration with the run's trained model as detector ("ours", at the threshold
//! of [`detection_threshold`]); and the semantic registration with the true-loop detector
//! VSG ("vsg": candidates anywhere on the map, the best verified, the registration started
//! from the verified match). The odometry table compares their odometry, the loop-closure
//! table their loop-closed trajectories and their false loops (frames more than 5 m apart
//! in the ground truth). The scans are simulated (or read) once and handed to each system's
//! own thread. A sequence's trajectories, loops, graphs and `metrics.json` stay in
//! `OUT/trajectories/NN/` and are reused by a run with the same frame limit and systems.

use super::Progress;
use super::config::{DataSource, ReproduceConfig};
use super::descriptor_scorer::DescriptorScorer;
use super::graph_scorer::GraphScorer;
use super::ground_truth::GroundTruth;
use super::log::RunLog;
use super::models::{OURS, VSG_NETWORK};
use super::prepare::{Role, simulation_options, trajectory_source};
use super::simulated_scans::SimulatedScans;
use super::slam_output::{write_json, write_slam_result};
use super::train::model_stem;
use super::vsg_scorer::{VsgScorer, vsg_loop_search, vsg_slam_config};
use anyhow::Context;
use semeval::{Evaluation, ScanContextConfig, ScoredPair};
use semgat::vsg::VsgConfig;
use semgat::{CpuBackend, ModelKind};
use semgraph::dataset::SequenceDir;
use semgraph::{ClassMap, LabelledScan};
use semreg::{
    BeamLayout, ClassPolicy, DatasetScans, Deskew, LoopClosureConfig, LoopScorer, OdometryConfig,
    ScanSource, SemanticConfig, SlamConfig, SlamRun, run_slam_on,
};
use semsim::Trajectory;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::mpsc::Receiver;
use std::time::Instant;

/// Scans the producer may run ahead of a system.
const PREFETCH: usize = 2;

/// The systems of the ATE tables.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum System {
    /// The registration without semantics, Intensity Scan Context detection.
    IscLoam,
    /// The semantic registration, the paper's model (trained by the run) as detector.
    Ours,
    /// The semantic registration, VSG as detector.
    Vsg,
}

impl System {
    /// All, in table order.
    pub const ALL: [System; 3] = [System::IscLoam, System::Ours, System::Vsg];

    /// The id in file names and `results.json`.
    pub fn id(self) -> &'static str {
        match self {
            System::IscLoam => "isc-loam",
            System::Ours => "ours",
            System::Vsg => "vsg",
        }
    }
}

/// A loop whose frames are farther apart than this in the ground truth is false (metres).
pub const FALSE_LOOP_M: f64 = 5.0;

/// The detection thresholds of the systems that learn theirs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Thresholds {
    /// The paper's model's ([`detection_threshold`]).
    pub ours: f32,
    /// VSG's: the threshold of its max F1 on the validation sequence's true revisits.
    pub vsg: f32,
}

/// What one system measured on one sequence.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrajectoryMeasurement {
    /// The sequence.
    pub sequence: String,
    /// [`System::id`].
    pub system: String,
    /// Frames driven.
    pub frames: usize,
    /// Loops accepted.
    pub loops: usize,
    /// ATE (RMSE, metres, SE(3)-aligned) of the odometry.
    pub ate_odometry: f64,
    /// ATE of the loop-closed trajectory.
    pub ate_loop_closure: f64,
    /// Accepted loops whose frames are more than [`FALSE_LOOP_M`] apart in the ground truth.
    #[serde(default)]
    pub false_loops: usize,
    /// The score each of the top candidates had to reach to be verified.
    pub score_threshold: f32,
    /// Frames per second of the system's own work (odometry, detection, verification,
    /// optimisation; producing the scans excluded), wall clock on its thread while the
    /// other system and the scan producer run beside it.
    pub scans_per_second: f64,
    /// The loop detection and verification settings the system ran with; a later run
    /// drives the system again when its settings differ (or were not recorded).
    #[serde(default)]
    pub loop_closure: Option<LoopClosureConfig>,
    /// VSG's detector settings ([`vsg_slam_config`]; none for the other systems); a later
    /// run drives VSG again when they differ (or were not recorded).
    #[serde(default)]
    pub vsg: Option<VsgConfig>,
}

/// Drives every sequence of the budget (see the module documentation), reusing the
/// sequences an earlier run finished.
///
/// # Errors
/// Scan, model, registration and writer errors naming their file or frame; a sequence
/// without ground truth.
pub fn measure_trajectories(
    config: &ReproduceConfig,
    thresholds: Thresholds,
    log: &RunLog,
    progress: Progress,
) -> anyhow::Result<Vec<TrajectoryMeasurement>> {
    let mut all = Vec::new();
    let frame_limit = config.budget.trajectories.frames;
    for name in &config.budget.trajectories.sequences {
        let started = Instant::now();
        let path = sequence_out(config, name).join("metrics.json");
        let stored = read_metrics(&path)?
            .filter(|done| done.frame_limit == frame_limit)
            .map(|done| done.systems)
            .unwrap_or_default();
        let mut measured = Vec::new();
        let mut to_drive = Vec::new();
        for system in System::ALL {
            let settings = recorded(&system_slam_config(config, system, thresholds)?.loops)?;
            let detector = detector_settings(system)?;
            match stored.iter().find(|m| {
                m.system == system.id()
                    && m.loop_closure.as_ref() == Some(&settings)
                    && m.vsg == detector
            }) {
                Some(done) => measured.push(done.clone()),
                None => to_drive.push(system),
            }
        }
        let reused = to_drive.is_empty();
        if !reused {
            let driven = drive_sequence(config, name, &to_drive, thresholds, progress)
                .with_context(|| format!("driving sequence {name}"))?;
            measured.extend(driven);
            measured.sort_by_key(|m| System::ALL.iter().position(|s| s.id() == m.system));
            let done = SequenceMetrics {
                frame_limit,
                systems: measured.clone(),
            };
            write_json(&path, &done)?;
        }
        let seconds = started.elapsed().as_secs_f64();
        log.record(
            "trajectories",
            name,
            seconds,
            reused,
            serde_json::to_value(&measured)?,
        )?;
        all.extend(measured);
    }
    Ok(all)
}

/// `settings` as `metrics.json` gives them back (written, then read), so that a recorded
/// system compares equal to the same settings today, floats included.
fn recorded<T: Serialize + DeserializeOwned>(settings: &T) -> anyhow::Result<T> {
    Ok(serde_json::from_str(&serde_json::to_string(settings)?)?)
}

/// The detector settings `system` records beside its loop settings: VSG's, as recorded.
fn detector_settings(system: System) -> anyhow::Result<Option<VsgConfig>> {
    match system {
        System::Vsg => Ok(Some(recorded(&vsg_slam_config())?)),
        System::IscLoam | System::Ours => Ok(None),
    }
}

fn sequence_out(config: &ReproduceConfig, name: &str) -> PathBuf {
    config.out.join("trajectories").join(name)
}

/// `OUT/trajectories/NN/metrics.json`: the systems' measurements and the frame limit they
/// were driven with (a run with another limit drives the sequence again; a system added,
/// or run with other loop settings, is driven alone).
#[derive(Serialize, Deserialize)]
struct SequenceMetrics {
    frame_limit: Option<usize>,
    systems: Vec<TrajectoryMeasurement>,
}

fn read_metrics(path: &Path) -> anyhow::Result<Option<SequenceMetrics>> {
    if !path.is_file() {
        return Ok(None);
    }
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let measured =
        serde_json::from_str(&text).with_context(|| format!("{}: not metrics", path.display()))?;
    Ok(Some(measured))
}

/// The scans of sequence `name` (read, or simulated as the run's prepare stage simulates
/// it, at every frame) through `systems`.
fn drive_sequence(
    config: &ReproduceConfig,
    name: &str,
    systems: &[System],
    thresholds: Thresholds,
    progress: Progress,
) -> anyhow::Result<Vec<TrajectoryMeasurement>> {
    let frames = config.budget.trajectories.frames.map(|n| 0..n);
    match &config.source {
        DataSource::Dataset { root, .. } => {
            let dir = SequenceDir::new(root, name);
            let scans = DatasetScans::new(dir.clone(), frames, true)?;
            let truth = GroundTruth::of_dataset(&dir, scans.frames())?;
            drive(config, name, systems, &scans, &truth, thresholds, progress)
        }
        DataSource::Kitti360 { .. } => {
            anyhow::bail!("a KITTI-360 run measures table 1 only: it drives no trajectory")
        }
        source => {
            let trajectory = Trajectory::load(&trajectory_source(source), name)?;
            let mut options = simulation_options(config, name, Role::Train);
            options.stride = 1;
            options.frames = frames;
            let scans = SimulatedScans::new(&trajectory, &options)?;
            let truth = scans.ground_truth();
            drive(config, name, systems, &scans, truth, thresholds, progress)
        }
    }
}

/// Scans sent to a system's thread: the frame number and the scan.
type ScanMessage = (usize, Arc<LabelledScan>);

/// What a system's thread finished with.
struct Finished {
    system: System,
    run: SlamRun,
    loop_closure: LoopClosureConfig,
}

/// Produces the scans on this thread and drives each of `systems` on a thread of its own.
fn drive<S: ScanSource + Sync>(
    config: &ReproduceConfig,
    name: &str,
    systems: &[System],
    scans: &S,
    truth: &GroundTruth,
    thresholds: Thresholds,
    progress: Progress,
) -> anyhow::Result<Vec<TrajectoryMeasurement>> {
    let frames = scans.frames();
    let stage = format!("trajectories {name}");
    let finished = std::thread::scope(|scope| -> anyhow::Result<Vec<Finished>> {
        let mut senders = Vec::new();
        let mut workers = Vec::new();
        for &system in systems {
            let (sender, receiver) = std::sync::mpsc::sync_channel::<ScanMessage>(PREFETCH);
            senders.push(sender);
            workers.push(scope.spawn(move || {
                run_system(config, system, thresholds, receiver)
                    .with_context(|| format!("{} at sequence {name}", system.id()))
            }));
        }
        'frames: for (done, &frame) in frames.iter().enumerate() {
            let scan = Arc::new(
                scans
                    .scan(frame)
                    .with_context(|| format!("frame {frame}"))?,
            );
            for sender in &senders {
                if sender.send((frame, Arc::clone(&scan))).is_err() {
                    // That system stopped with an error, which its join below returns.
                    break 'frames;
                }
            }
            progress(&stage, done + 1, frames.len());
        }
        drop(senders);
        workers
            .into_iter()
            .map(|w| {
                w.join()
                    .map_err(|_| anyhow::anyhow!("a system of sequence {name} panicked"))?
            })
            .collect()
    })?;
    finished
        .into_iter()
        .map(|f| {
            let dir = sequence_out(config, name).join(f.system.id());
            let ate = write_slam_result(&dir, &f.run.result, truth)?;
            let rmse = |a: Option<semeval::ate::AteReport>| {
                a.map(|a| a.rmse)
                    .with_context(|| format!("sequence {name} has no ground-truth poses"))
            };
            Ok(TrajectoryMeasurement {
                sequence: name.to_string(),
                system: f.system.id().to_string(),
                frames: f.run.result.frames.len(),
                loops: f.run.result.loops.len(),
                false_loops: ate.false_loops(FALSE_LOOP_M),
                score_threshold: f.loop_closure.score_threshold,
                ate_odometry: rmse(ate.odometry)?,
                ate_loop_closure: rmse(ate.optimized)?,
                scans_per_second: f.run.scans_per_second(),
                loop_closure: Some(recorded(&f.loop_closure)?),
                vsg: detector_settings(f.system)?,
            })
        })
        .collect()
}

/// Drives `system` over the scans `received`, in order, until the sender is done.
fn run_system(
    config: &ReproduceConfig,
    system: System,
    thresholds: Thresholds,
    received: Receiver<ScanMessage>,
) -> anyhow::Result<Finished> {
    let semantic =
        || ClassPolicy::semantic(&ClassMap::semantic_kitti(), &SemanticConfig::default());
    let (mut scorer, policy): (Box<dyn LoopScorer>, ClassPolicy) = match system {
        System::IscLoam => (
            Box::new(DescriptorScorer::new(ScanContextConfig::intensity())),
            ClassPolicy::geometric(),
        ),
        System::Ours => {
            let stem = model_stem(config, OURS);
            let scorer = GraphScorer::<CpuBackend>::load(ModelKind::Slc, &stem, config.seed)
                .with_context(|| format!("loading {}", stem.display()))?;
            (Box::new(scorer), semantic()?)
        }
        System::Vsg => {
            let stem = model_stem(config, VSG_NETWORK);
            let scorer = VsgScorer::<CpuBackend>::load(&stem, vsg_slam_config(), config.seed)
                .with_context(|| format!("loading {}", stem.display()))?;
            (Box::new(scorer), semantic()?)
        }
    };
    let slam = system_slam_config(config, system, thresholds)?;
    let loop_closure = slam.loops;
    let run = run_slam_on(
        received.into_iter().map(Ok),
        slam,
        policy,
        scorer.as_mut(),
        &mut |_| {},
    )?;
    Ok(Finished {
        system,
        run,
        loop_closure,
    })
}

/// `system`'s SLAM settings: [`slam_config`] at its detection threshold, and VSG's own
/// loop search.
pub fn system_slam_config(
    config: &ReproduceConfig,
    system: System,
    thresholds: Thresholds,
) -> anyhow::Result<SlamConfig> {
    let threshold = match system {
        System::IscLoam => DescriptorScorer::SCORE_THRESHOLD,
        System::Ours => thresholds.ours,
        System::Vsg => thresholds.vsg,
    };
    let mut slam = slam_config(config, threshold)?;
    if system == System::Vsg {
        vsg_loop_search(&mut slam.loops);
    }
    Ok(slam)
}

/// The score the run's model must give each of the top candidates of a query for them to be
/// verified: the threshold of its max F1 on the validation sequence's pairs (its operating
/// point on held-out places; registration then verifies every candidate), never above the
/// published node's 0.999, which is the released model's calibration (a briefly trained
/// model may never reach it). The published value when the pairs give no curve.
pub fn detection_threshold(validation: &[ScoredPair]) -> f32 {
    let published = LoopClosureConfig::default().score_threshold;
    Evaluation::curve(validation)
        .best_point()
        .map_or(published, |best| {
            #[allow(clippy::cast_possible_truncation)] // a probability in [0, 1]
            let threshold = best.threshold as f32;
            threshold.min(published)
        })
}

/// The SLAM settings of both systems: deskewed odometry with the run's sensor rings, loop
/// candidates verified when the top ones score `threshold` or more.
fn slam_config(config: &ReproduceConfig, threshold: f32) -> anyhow::Result<SlamConfig> {
    let mut slam = SlamConfig {
        odometry: OdometryConfig {
            beams: BeamLayout::new(config.lidar.elevations_deg.clone())?,
            deskew: Deskew::ConstantVelocity,
            ..OdometryConfig::default()
        },
        ..SlamConfig::default()
    };
    slam.loops.score_threshold = threshold;
    slam.loops.seed = config.seed;
    Ok(slam)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pair(positive: bool, score: f64) -> ScoredPair {
        ScoredPair {
            i: 0,
            j: 1,
            positive,
            score,
        }
    }

    #[test]
    fn every_systems_loop_settings_come_back_from_metrics_json_as_they_went_in() {
        // A setting JSON cannot hold (VSG's unbounded search radius once was an infinite
        // float, written as `null`) would fail here instead of driving VSG on every run.
        let config = ReproduceConfig::quick("unused");
        let thresholds = Thresholds {
            ours: 0.093_575_84,
            vsg: 0.212_882_58,
        };
        for system in System::ALL {
            let settings = system_slam_config(&config, system, thresholds)
                .unwrap()
                .loops;
            assert_eq!(recorded(&settings).unwrap(), settings, "{}", system.id());
        }
        let vsg = system_slam_config(&config, System::Vsg, thresholds).unwrap();
        assert_eq!(vsg.loops.radius_per_travel, None);
        assert_eq!(vsg.loops.fitness, super::super::vsg_scorer::VSG_FITNESS);
        assert_eq!(vsg.loops.cooldown_keyframes, 4);
        let detector = vsg_slam_config();
        assert_eq!(
            detector_settings(System::Vsg).unwrap(),
            Some(detector.clone())
        );
        assert!(detector.revisit_radius < FALSE_LOOP_M as f32);
    }

    #[test]
    fn the_detection_threshold_is_the_validation_max_f1_point_at_most_the_published() {
        // At 0.9: P = 1, R = 2/3, F1 0.8; at 0.8: P = 3/4, R = 1, F1 0.857, the best.
        let scored = [
            pair(true, 0.99),
            pair(true, 0.9),
            pair(false, 0.85),
            pair(true, 0.8),
            pair(false, 0.2),
        ];
        assert_eq!(detection_threshold(&scored), 0.8);
        // Capped at the published node's threshold, which it also is without pairs.
        assert_eq!(
            detection_threshold(&[pair(true, 0.9999), pair(false, 0.1)]),
            0.999
        );
        assert_eq!(detection_threshold(&[]), 0.999);
    }
}
