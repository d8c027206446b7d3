//! The loop-closing SLAM run and what it does with a misbehaving scorer.

use crate::common::{Street, street_pose};
use semgraph::LabelledScan;
use semreg::{
    ClassPolicy, Deskew, Error, LoopClosureConfig, LoopScorer, OdometryConfig, Slam, SlamConfig,
};

/// A scorer that returns one score fewer than it is asked for.
struct ShortScorer;

impl LoopScorer for ShortScorer {
    fn add_keyframe(&mut self, _keyframe: usize, _scan: &LabelledScan) -> semreg::Result<()> {
        Ok(())
    }

    fn score(&mut self, _query: usize, candidates: &[usize]) -> semreg::Result<Vec<f32>> {
        Ok(vec![1.0; candidates.len().saturating_sub(1)])
    }
}

#[test]
fn a_scorer_returning_too_few_scores_is_an_error_not_a_silently_skipped_candidate() {
    let street = Street::new(3, 100.0);
    let config = SlamConfig {
        odometry: OdometryConfig {
            deskew: Deskew::Off,
            ..OdometryConfig::default()
        },
        // Every earlier keyframe is a candidate from the second metre on.
        loops: LoopClosureConfig {
            min_travel: 0.5,
            radius_per_travel: Some(1e3),
            ..LoopClosureConfig::default()
        },
        ..SlamConfig::default()
    };
    let mut scorer = ShortScorer;
    let mut slam = Slam::new(config, ClassPolicy::geometric(), &mut scorer);
    let mut outcome = Ok(());
    for frame in 0..4 {
        let scan = street.scan(&street_pose(frame as f64, 0.0, 0.0), 600, 0.0, frame as u64);
        if let Err(e) = slam.add_scan(frame, &scan) {
            outcome = Err(e);
            break;
        }
    }
    match outcome {
        Err(Error::Scorer(message)) => assert!(message.contains("scores for"), "{message}"),
        other => panic!("expected a scorer error, got {other:?}"),
    }
}
