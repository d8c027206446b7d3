//! The pose graph pulls a drifting two-lap drive back onto the truth through its loops and
//! shrugs off a false loop.

use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use semreg::math::Iso3;
use semreg::{EdgeKind, OptimizerConfig, PoseEdge, PoseGraph, RobustKernel, information, optimize};

const PER_LAP: usize = 120;

/// Two laps of a 30 m circle (with a gentle climb and fall), 240 poses.
fn truth() -> Vec<Iso3> {
    (0..=2 * PER_LAP)
        .map(|i| {
            let a = i as f64 / PER_LAP as f64 * std::f64::consts::TAU;
            Iso3::new(
                Vector3::new(
                    30.0 * a.sin(),
                    30.0 * (1.0 - a.cos()),
                    0.5 * (2.0 * a).sin(),
                ),
                Vector3::new(0.0, 0.0, a),
            )
        })
        .collect()
}

/// Odometry: true steps with noise and a yaw bias, chained from the first pose.
fn drifting_graph(truth: &[Iso3]) -> PoseGraph {
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let mut noisy = |s: f64| rng.random_range(-s..s);
    let mut poses = vec![truth[0]];
    for w in truth.windows(2) {
        let step = w[0].inverse() * w[1];
        let error = Iso3::new(
            Vector3::new(noisy(0.03), noisy(0.03), noisy(0.01)),
            Vector3::new(noisy(0.002), noisy(0.002), 0.003 + noisy(0.002)),
        );
        let last = poses[poses.len() - 1];
        poses.push(last * step * error);
    }
    PoseGraph::from_odometry(&poses, information(0.05, 0.005))
}

/// Loops from pose `i` of the second lap to the same place of the first.
fn add_loops(graph: &mut PoseGraph, truth: &[Iso3], false_loop: bool) {
    for (k, i) in (PER_LAP..=2 * PER_LAP).step_by(13).enumerate() {
        let j = i - PER_LAP;
        // The false one claims pose i is where pose j + 60 (the far side) was.
        let (from, measurement) = if false_loop && k == 4 {
            (j + 60, Iso3::translation(0.5, 0.0, 0.0))
        } else {
            (j, truth[j].inverse() * truth[i])
        };
        graph
            .add_edge(PoseEdge {
                from,
                to: i,
                measurement,
                information: information(0.1, 0.01),
                kind: EdgeKind::Loop,
            })
            .unwrap();
    }
}

fn max_error(poses: &[Iso3], truth: &[Iso3]) -> f64 {
    poses
        .iter()
        .zip(truth)
        .map(|(p, t)| (p.translation.vector - t.translation.vector).norm())
        .fold(0.0, f64::max)
}

#[test]
fn loops_pull_a_drifting_drive_back_onto_the_truth() {
    let truth = truth();
    let mut graph = drifting_graph(&truth);
    let drift = max_error(&graph.poses, &truth);
    assert!(drift > 5.0, "the odometry should drift: {drift}");
    add_loops(&mut graph, &truth, false);
    let report = optimize(&mut graph, &OptimizerConfig::default()).unwrap();
    let error = max_error(&graph.poses, &truth);
    // The loops tie the laps together and close the first one; what remains is the shape
    // error of a lap driven with a yaw bias, which no loop here observes.
    assert!(
        error < 1.5 && error < 0.1 * drift,
        "max error {error} m (odometry {drift} m)"
    );
    assert!(report.final_cost < report.initial_cost);
    assert!(
        report.loop_weights.iter().all(|w| *w > 0.5),
        "{:?}",
        report.loop_weights
    );
}

#[test]
fn one_false_loop_in_ten_is_switched_off() {
    let truth = truth();
    let mut graph = drifting_graph(&truth);
    add_loops(&mut graph, &truth, true);
    let mut plain = graph.clone();
    let report = optimize(&mut graph, &OptimizerConfig::default()).unwrap();
    let error = max_error(&graph.poses, &truth);
    let mut clean = drifting_graph(&truth);
    add_loops(&mut clean, &truth, false);
    optimize(&mut clean, &OptimizerConfig::default()).unwrap();
    // Within 10 cm of the solution without the false loop.
    let beside = max_error(&graph.poses, &clean.poses);
    assert!(
        beside < 0.1,
        "{beside} m from the clean solution (max error {error} m)"
    );
    assert!(report.loop_weights[4] < 0.01, "{:?}", report.loop_weights);
    let trusted = report
        .loop_weights
        .iter()
        .enumerate()
        .filter(|(k, w)| *k != 4 && **w > 0.5);
    assert_eq!(report.loop_weights.len(), 10);
    assert_eq!(trusted.count(), 9, "{:?}", report.loop_weights);
    // Without the kernel the false loop bends the trajectory by metres.
    let least_squares = OptimizerConfig {
        loop_kernel: RobustKernel::None,
        ..OptimizerConfig::default()
    };
    optimize(&mut plain, &least_squares).unwrap();
    assert!(max_error(&plain.poses, &truth) > 2.0);
}

#[test]
fn an_indefinite_information_matrix_or_a_nan_pose_is_refused_before_optimising() {
    let truth = truth();
    let mut graph = drifting_graph(&truth);
    let mut indefinite = information(0.1, 0.01);
    indefinite[(2, 2)] = -indefinite[(2, 2)];
    let edge = PoseEdge {
        from: 0,
        to: PER_LAP,
        measurement: Iso3::identity(),
        information: indefinite,
        kind: EdgeKind::Loop,
    };
    let message = graph.add_edge(edge).unwrap_err().to_string();
    assert!(message.contains("positive semi-definite"), "{message}");
    graph.poses[7].translation.vector.x = f64::NAN;
    let message = optimize(&mut graph, &OptimizerConfig::default())
        .unwrap_err()
        .to_string();
    assert!(message.contains("pose 7"), "{message}");
}
