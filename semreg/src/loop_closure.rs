//! The loop-closure back-end of the paper's system: candidates by travelled distance and
//! position, a pluggable scorer (the paper's network, Intensity Scan Context, ...), and
//! geometric verification of the best-scoring candidates by registration.

use crate::Result;
use crate::fitness::{Fitness, FitnessThresholds};
use crate::math::Iso3;
use crate::registration::RegistrationConfig;
use rand::SeedableRng;
use semgraph::LabelledScan;
use serde::{Deserialize, Serialize};

/// Scores keyframes against each other; higher means more likely the same place.
///
/// The SLAM run calls [`LoopScorer::add_keyframe`] once per keyframe, in order, before the
/// keyframe is queried or offered as a candidate, so that an implementation can describe
/// each scan once (e.g. encode its semantic graph) and compare cached descriptors.
pub trait LoopScorer {
    /// Describes keyframe `keyframe` (0, 1, 2, ... in order) from its labelled scan.
    ///
    /// # Errors
    /// [`crate::Error::Scorer`] (or any crate error) when the scan cannot be described.
    fn add_keyframe(&mut self, keyframe: usize, scan: &LabelledScan) -> Result<()>;

    /// The similarity of keyframe `query` to each of `candidates`, in their order.
    ///
    /// # Errors
    /// [`crate::Error::Scorer`] when scoring fails.
    fn score(&mut self, query: usize, candidates: &[usize]) -> Result<Vec<f32>>;

    /// The pose of keyframe `query` in keyframe `candidate`'s sensor frame, when the last
    /// [`LoopScorer::score`] of `query` measured it (e.g. by matching the two scans); the
    /// verification's registration starts there instead of at the pose graph's estimate,
    /// which drift may have carried far off. `None` (the default): the pose graph's.
    fn initial_guess(&self, query: usize, candidate: usize) -> Option<Iso3> {
        let _ = (query, candidate);
        None
    }
}

/// Settings of loop detection and verification.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LoopClosureConfig {
    /// A candidate must lie more than this far back along the trajectory (m).
    pub min_travel: f64,
    /// A candidate must be within this fraction of the distance travelled since it (SGPR's
    /// ROS node: 0.02, i.e. the radius grows with the drift that may have accumulated);
    /// `None`: anywhere on the map.
    pub radius_per_travel: Option<f64>,
    /// At most this many candidates are scored (a seeded random subset).
    pub max_candidates: usize,
    /// The best `top_k` candidates are considered...
    pub top_k: usize,
    /// ...when each scores at least this.
    pub score_threshold: f32,
    /// Keyframes on each side of the match that form the verification submap.
    pub submap_keyframes: usize,
    /// After an accepted loop, this many keyframes are not queried.
    pub cooldown_keyframes: usize,
    /// Registration of the query to the submap.
    pub registration: RegistrationConfig,
    /// Acceptance of that registration.
    pub fitness: FitnessThresholds,
    /// Seed of the candidate sampling.
    pub seed: u64,
}

impl Default for LoopClosureConfig {
    /// The published node: 20 m, 2 % radius, 64 candidates, the top 3 all at 0.999 or more;
    /// ISC-LOAM's verification (submap of the match's neighbours, 2 m² association) and a
    /// 40-keyframe pause after a loop.
    fn default() -> Self {
        LoopClosureConfig {
            min_travel: 20.0,
            radius_per_travel: Some(0.02),
            max_candidates: 64,
            top_k: 3,
            score_threshold: 0.999,
            submap_keyframes: 2,
            cooldown_keyframes: 40,
            registration: RegistrationConfig {
                associations: 8,
                steps: 3,
                max_neighbour_distance_sq: 2.0,
                ..RegistrationConfig::default()
            },
            fitness: FitnessThresholds::default(),
            seed: 0,
        }
    }
}

/// An accepted loop constraint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoopConstraint {
    /// The frame that closed the loop.
    pub query_frame: usize,
    /// The earlier frame it matched.
    pub match_frame: usize,
    /// The scorer's similarity.
    pub score: f32,
    /// The verification registration's fitness.
    pub fitness: Fitness,
    /// The pose of the query in the match's frame, from registration.
    pub relative: Iso3,
}

/// Candidate keyframes for `query`: more than `min_travel` back along the trajectory and
/// (when `radius_per_travel` is set) within that fraction of the distance travelled since,
/// a seeded random subset of at most `max_candidates`, ascending.
///
/// `positions` and `travelled` (cumulative path length) hold one entry per keyframe up to
/// and including `query`.
pub fn loop_candidates(
    query: usize,
    positions: &[[f64; 3]],
    travelled: &[f64],
    config: &LoopClosureConfig,
) -> Vec<usize> {
    let (Some(here), Some(&now)) = (positions.get(query), travelled.get(query)) else {
        return Vec::new();
    };
    let mut found: Vec<usize> = (0..query)
        .filter(|&i| {
            let since = now - travelled[i];
            let d = positions[i]
                .iter()
                .zip(here)
                .map(|(a, b)| (a - b).powi(2))
                .sum::<f64>()
                .sqrt();
            since > config.min_travel && config.radius_per_travel.is_none_or(|r| d < since * r)
        })
        .collect();
    if found.len() > config.max_candidates {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(config.seed ^ query as u64);
        let picks = rand::seq::index::sample(&mut rng, found.len(), config.max_candidates);
        let mut subset: Vec<usize> = picks.into_iter().map(|i| found[i]).collect();
        subset.sort_unstable();
        found = subset;
    }
    found
}

/// The candidates to verify, best score first: the `top_k` best when each of them reaches
/// the threshold (the published rule), else none.
pub fn best_candidates(
    candidates: &[usize],
    scores: &[f32],
    config: &LoopClosureConfig,
) -> Vec<(usize, f32)> {
    let mut ranked: Vec<(usize, f32)> = candidates
        .iter()
        .copied()
        .zip(scores.iter().copied())
        .collect();
    ranked.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    ranked.truncate(config.top_k.max(1));
    if ranked.is_empty()
        || ranked
            .iter()
            .any(|(_, s)| s.is_nan() || *s < config.score_threshold)
    {
        return Vec::new();
    }
    ranked
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn candidates_need_travel_and_proximity() {
        // A straight drive out along x for 100 m and back, 1 m per keyframe.
        let mut positions = Vec::new();
        for i in 0..=100 {
            positions.push([i as f64, 0.0, 0.0]);
        }
        for i in (0..100).rev() {
            positions.push([i as f64, 0.5, 0.0]);
        }
        let travelled: Vec<f64> = (0..positions.len()).map(|i| i as f64).collect();
        let config = LoopClosureConfig::default();
        // Keyframe 150 is at x = 50 after 150 m: keyframe 50 is 100 m back, 0.5 m away
        // (radius 2 m); keyframes 49 and 51 are 1.1 m away (radius 2.02 and 1.98 m).
        let found = loop_candidates(150, &positions, &travelled, &config);
        assert_eq!(found, vec![49, 50, 51]);
        // Keyframe 110 is at x = 90, only 20 m after keyframe 90, and 21 m after keyframe 89,
        // which is 1.12 m away against a 0.42 m radius.
        assert!(loop_candidates(110, &positions, &travelled, &config).is_empty());
        let few = LoopClosureConfig {
            max_candidates: 2,
            ..config
        };
        let subset = loop_candidates(150, &positions, &travelled, &few);
        assert_eq!(subset.len(), 2);
        assert!(subset.iter().all(|i| [49, 50, 51].contains(i)));
        assert_eq!(subset, loop_candidates(150, &positions, &travelled, &few));
    }

    #[test]
    fn the_top_candidates_must_all_pass_the_threshold() {
        let config = LoopClosureConfig::default();
        let c = [4, 7, 9, 12];
        assert_eq!(
            best_candidates(&c, &[0.9995, 0.5, 0.9999, 0.9991], &config),
            vec![(9, 0.9999), (4, 0.9995), (12, 0.9991)]
        );
        assert!(best_candidates(&c, &[0.9995, 0.5, 0.9999, 0.99], &config).is_empty());
        let one = LoopClosureConfig { top_k: 1, ..config };
        assert_eq!(
            best_candidates(&c, &[0.9995, 0.5, 0.9999, 0.99], &one),
            vec![(9, 0.9999)]
        );
    }
}
