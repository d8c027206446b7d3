//! How VSG's loop verification sees a sequence: every fifth frame of a full `--kitti` run's
//! simulated sequence is queried against every frame more than the minimum travel back, as
//! the trajectory stage's VSG system queries it; when the best candidate reaches the
//! detection threshold, it is registered to the submap of its neighbours as the SLAM run's
//! verification registers it (the submap laid out with ground-truth poses). One CSV line
//! per verification on stdout: the frames, the score, their ground-truth distance, and the
//! registration's mean residual and inlier ratio. `VSG_FITNESS` was set from this survey of
//! the training sequences.
//!
//! ```text
//! cargo run --release -p xtask --example vsg_fitness_survey -- \
//!     ../shared/kitti /work/runs/kitti 09 0.2129 > survey-09.csv
//! ```
//!
//! Arguments: the KITTI poses folder, the run's folder (its `models/vsg-network`), the
//! sequence and VSG's detection threshold (the run's `score_threshold` of system `vsg`).

use anyhow::Context;
use semgat::CpuBackend;
use semgraph::ClassMap;
use semgraph::calib::lidar_poses;
use semreg::{
    ClassPolicy, Features, LoopScorer, Odometry, ScanSource, SemanticConfig, Target, register,
};
use std::io::Write;
use std::path::PathBuf;
use xtask::pipeline::config::{DataSource, ReproduceConfig};
use xtask::pipeline::models::VSG_NETWORK;
use xtask::pipeline::prepare::{Role, simulation_options};
use xtask::pipeline::simulated_scans::SimulatedScans;
use xtask::pipeline::train::model_stem;
use xtask::pipeline::trajectories::{System, Thresholds, system_slam_config};
use xtask::pipeline::vsg_scorer::{VsgScorer, vsg_slam_config};

/// Every this many frames is a query.
const QUERY_EVERY: usize = 5;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [kitti, run, sequence, threshold] = args.as_slice() else {
        anyhow::bail!("usage: vsg_fitness_survey KITTI_DIR RUN_DIR SEQUENCE THRESHOLD");
    };
    let threshold: f32 = threshold
        .parse()
        .with_context(|| format!("threshold {threshold}"))?;
    let kitti = PathBuf::from(kitti);
    let config = ReproduceConfig::full(run, DataSource::Kitti(kitti.clone()));
    let trajectory = semsim::Trajectory::load(&semsim::TrajectorySource::Kitti(kitti), sequence)?;
    let mut options = simulation_options(&config, sequence, Role::Train);
    options.stride = 1;
    let scans = SimulatedScans::new(&trajectory, &options)?;
    let truth = scans.ground_truth();
    let camera = truth.camera.as_ref().context("no ground-truth poses")?;
    let poses = lidar_poses(camera, &truth.tr);
    let thresholds = Thresholds {
        ours: threshold,
        vsg: threshold,
    };
    let slam = system_slam_config(&config, System::Vsg, thresholds)?;
    let policy = ClassPolicy::semantic(&ClassMap::semantic_kitti(), &SemanticConfig::default())?;
    let stem = model_stem(&config, VSG_NETWORK);
    let mut scorer = VsgScorer::<CpuBackend>::load(&stem, vsg_slam_config(), config.seed)?;
    let mut odometry = Odometry::new(slam.odometry.clone(), policy.clone());
    let mut features = Vec::new();
    let mut travelled = vec![0.0];
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "query,match,score,distance_m,mean_residual,inlier_ratio"
    )?;
    for &frame in scans.frames() {
        let scan = scans.scan(frame)?;
        features.push(odometry.step(&scan).features);
        scorer.add_keyframe(frame, &scan)?;
        if frame > 0 {
            let step = poses[frame].translation.vector - poses[frame - 1].translation.vector;
            travelled.push(travelled[frame - 1] + step.norm());
        }
        if !frame.is_multiple_of(QUERY_EVERY) {
            continue;
        }
        let candidates: Vec<usize> = (0..frame)
            .filter(|&c| travelled[frame] - travelled[c] > slam.loops.min_travel)
            .collect();
        let scores = scorer.score(frame, &candidates)?;
        let Some((best, &score)) = scores.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1))
        else {
            continue;
        };
        if score < slam.loops.score_threshold {
            continue;
        }
        let matched = candidates[best];
        let around = slam.loops.submap_keyframes;
        let mut submap = Features::default();
        for n in matched.saturating_sub(around)..=(matched + around).min(frame - 1) {
            submap.extend(&features[n].transformed(&(poses[matched].inverse() * poses[n])));
        }
        let start = scorer
            .initial_guess(frame, matched)
            .context("VSG verified no match")?;
        let distance = (poses[frame].translation.vector - poses[matched].translation.vector).norm();
        let (residual, inliers) = match register(
            &features[frame],
            &Target::new(&submap),
            &policy,
            &start,
            &slam.loops.registration,
        ) {
            Ok(r) => (r.fitness.mean_residual, r.fitness.inlier_ratio),
            Err(semreg::Error::TooFewCorrespondences { .. }) => (f64::NAN, 0.0),
            Err(e) => return Err(e.into()),
        };
        writeln!(
            out,
            "{frame},{matched},{score:.4},{distance:.2},{residual:.4},{inliers:.4}"
        )?;
    }
    Ok(())
}
