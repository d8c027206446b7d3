//! Semantic odometry, then loop-closing SLAM with a loop detector of your own (a
//! [`LoopScorer`]), on a simulated drive down a street and back (scans from `semsim`, a
//! dev-dependency; with the real dataset, [`semreg::DatasetScans`] reads a sequence folder).
//!
//! `cargo run -p semreg --example odometry_and_slam`

use semgraph::math::Iso3;
use semgraph::{ClassMap, LabelledScan};
use semreg::{
    ClassPolicy, Deskew, LoopClosureConfig, LoopScorer, Odometry, OdometryConfig, SemanticConfig,
    SlamConfig, run_slam_on,
};
use semsim::{FrameSimulator, Phenomenon, SequenceOptions, Trajectory};

/// A toy place descriptor: the share of each raw semantic class among a scan's points,
/// compared by cosine similarity. Any detector (a network, Scan Context, ...) plugs in the
/// same way.
#[derive(Default)]
struct ClassHistogram {
    keyframes: Vec<Vec<f32>>,
}

impl LoopScorer for ClassHistogram {
    fn add_keyframe(&mut self, keyframe: usize, scan: &LabelledScan) -> semreg::Result<()> {
        assert_eq!(keyframe, self.keyframes.len(), "keyframes arrive in order");
        let mut histogram = vec![0f32; 260];
        for label in &scan.labels {
            if let Some(bin) = histogram.get_mut(usize::from(label.semantic())) {
                *bin += 1.0;
            }
        }
        let norm = histogram
            .iter()
            .map(|x| x * x)
            .sum::<f32>()
            .sqrt()
            .max(1e-9);
        self.keyframes
            .push(histogram.into_iter().map(|x| x / norm).collect());
        Ok(())
    }

    fn score(&mut self, query: usize, candidates: &[usize]) -> semreg::Result<Vec<f32>> {
        let q = &self.keyframes[query];
        Ok(candidates
            .iter()
            .map(|&c| q.iter().zip(&self.keyframes[c]).map(|(a, b)| a * b).sum())
            .collect())
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // 20 m down the first street of the generated drive and back: the last scans revisit
    // the first ones, driven the other way round. Scans taken standing (no motion
    // distortion), as the drive back replays the drive there.
    let trajectory = Trajectory::generated("00");
    let mut options = SequenceOptions::new("unused", "00");
    let standing: Vec<Phenomenon> = Phenomenon::ALL
        .into_iter()
        .filter(|p| *p != Phenomenon::MotionDistortion)
        .collect();
    options.set_phenomena(&standing);
    let simulator = FrameSimulator::new(&trajectory, &options)?;
    // The car stops at the far end before it backs up: the odometry's constant-velocity
    // prediction would otherwise start the first scan back 1.6 m off.
    let positions: Vec<usize> = (0..25).chain([24, 24]).chain((0..24).rev()).collect();
    let scans: Vec<LabelledScan> = positions
        .iter()
        .map(|&p| {
            let simulated = simulator.scan(p);
            LabelledScan {
                scan: simulated.scan,
                labels: simulated.labels,
                dropped_non_finite: 0,
            }
        })
        .collect();
    // The ground-truth pose of the i-th scan in the frame of the first.
    let truth = |i: usize| {
        simulator.sensor_pose(positions[0]).inverse() * simulator.sensor_pose(positions[i])
    };
    let error =
        |pose: &Iso3, i: usize| (pose.translation.vector - truth(i).translation.vector).norm();
    let end = scans.len() - 1;

    // Semantic odometry: dynamic classes removed, same-label correspondences.
    let policy = ClassPolicy::semantic(&ClassMap::semantic_kitti(), &SemanticConfig::default())?;
    let odometry_config = OdometryConfig {
        deskew: Deskew::Off,
        ..OdometryConfig::default()
    };
    let mut odometry = Odometry::new(odometry_config.clone(), policy.clone());
    let poses: Vec<Iso3> = scans.iter().map(|scan| odometry.step(scan).pose).collect();
    println!(
        "odometry: {} scans, error at the last {:.3} m",
        scans.len(),
        error(&poses[end], end)
    );

    // The same scans through SLAM with the histogram detector; the verification
    // (registration and its fitness) decides which candidates become loops.
    let config = SlamConfig {
        odometry: odometry_config,
        loops: LoopClosureConfig {
            min_travel: 15.0,
            score_threshold: 0.9,
            ..LoopClosureConfig::default()
        },
        ..SlamConfig::default()
    };
    let mut scorer = ClassHistogram::default();
    let run = run_slam_on(
        scans.iter().enumerate().map(Ok),
        config,
        policy,
        &mut scorer,
        &mut |_| {},
    )?;
    for l in &run.result.loops {
        let apart = (truth(l.query_frame).translation.vector
            - truth(l.match_frame).translation.vector)
            .norm();
        println!(
            "loop: scan {} to scan {} (score {:.3}; {apart:.2} m apart in the ground truth)",
            l.query_frame, l.match_frame, l.score
        );
    }
    println!(
        "slam: {} loops, error at the last scan {:.3} m ({:.1} scans/s)",
        run.result.loops.len(),
        error(&run.result.optimized[end], end),
        scans.len() as f64 / run.busy.as_secs_f64()
    );
    Ok(())
}
