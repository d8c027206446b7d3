//! VSG as the SLAM run's loop scorer: each keyframe's semantic graph built once, with its
//! landmark-distance signature and graph vector; a query's candidates ranked by signature,
//! the best verified by graph matching, the scores fused (`semgat::vsg`); the verified
//! match's pose handed to the registration as its starting point.

use super::keyframes::{Keyframes, scorer_error};
use super::network::frame_input;
use super::trajectories::FALSE_LOOP_M;
use nalgebra::{Translation3, UnitQuaternion, Vector3};
use semgat::FusedBackend;
use semgat::vsg::{Verified, VsgConfig};
use semgat::{Model, ModelConfig, checkpoint};
use semgraph::math::Iso3;
use semgraph::{
    GraphConfig, LabelledScan, SemanticGraph, build_graph, landmark_signature, match_graphs,
    signature_similarity,
};
use semreg::{FitnessThresholds, LoopScorer};
use std::collections::BTreeMap;
use std::path::Path;

/// What VSG keeps of a keyframe.
struct Described {
    graph: SemanticGraph,
    signature: Vec<f32>,
    vector: Vec<f32>,
}

/// A [`LoopScorer`] running VSG with a trained network.
pub struct VsgScorer<B: FusedBackend> {
    model: Model<B>,
    model_config: ModelConfig,
    config: VsgConfig,
    graphs: GraphConfig,
    device: B::Device,
    keyframes: Keyframes<Described>,
    /// The verifications of the last query, by candidate.
    verified: BTreeMap<usize, Verified>,
    seed: u64,
}

/// VSG's detection threshold where none was learnt on a validation sequence: a third of the
/// lighter scan's landmarks matched within the revisit radius.
pub const VSG_SCORE_THRESHOLD: f32 = 0.33;

/// The acceptance of VSG's loop registrations: at least half of the query's features
/// inliers, as ISC-LOAM's, and a mean residual of at most 0.18 m instead of its 0.1 m.
///
/// The registration of a VSG candidate refines a landmark match, and its gate only has to
/// reject the false ones. On the training sequences 09 and 10 of the full `--kitti` run,
/// VSG's best candidate above its threshold (every fifth frame a query, with
/// [`vsg_slam_config`]) was verified 229 times, 227 times a false one (frames more than
/// [`FALSE_LOOP_M`] apart): the inlier ratio reached at most 0.42 and the mean residual
/// never went below 0.186 m, so each bound alone rejects all of them (`cargo run --release
/// -p xtask --example vsg_fitness_survey`). The two true ones, 09's end passing its start
/// 4.1-4.4 m away, failed as well (residuals 0.23-0.25 m, inlier ratios 0.27): that world
/// had two grounds there, KITTI's heights 3.1 m apart. In the world of 09 levelled
/// ([`semsim::Trajectory::levelled`]), the same survey verifies 160 candidates: the 156
/// false ones all rejected (none within both bounds), and 09's end (queries 1575-1590
/// against frames 0-22, 1.0-2.2 m away) matched at scores 0.76-0.86 and accepted (residuals
/// 0.092-0.116 m, inlier ratios 0.58-0.66). ISC-LOAM's 0.1 m rejected true revisits where
/// parked cars and foliage had changed.
pub const VSG_FITNESS: FitnessThresholds = FitnessThresholds {
    max_mean_residual: 0.18,
    min_inlier_ratio: 0.5,
};

/// VSG's settings in SLAM: those of the place-recognition runs, but with the SLAM tables'
/// definition of a true loop (frames at most [`FALSE_LOOP_M`] apart in 3-D) instead of the
/// protocols' (3 m in the horizontal plane): the height the match measures counts, and the
/// radius is [`FALSE_LOOP_M`] less ten of the matching's distance sigmas (0.5 m), so that
/// the error of a match's distance cannot make an accepted loop false. A loop between
/// scans 3-5 m apart is as true and as useful to the pose graph as a closer one.
pub fn vsg_slam_config() -> VsgConfig {
    let config = VsgConfig::semantic_kitti();
    #[allow(clippy::cast_possible_truncation)] // metres
    let revisit_radius = FALSE_LOOP_M as f32 - 10.0 * config.distance_sigma;
    VsgConfig {
        revisit_radius,
        count_height: true,
        ..config
    }
}

/// The loop search VSG is built for: candidates anywhere on the map more than the minimum
/// travel back (every one ranked, no radius around the drifting pose estimate, no
/// subsample), the best verified candidate alone deciding, its registration accepted by
/// [`VSG_FITNESS`].
///
/// After a loop, VSG pauses only until the next loop's submap can begin where this one's
/// ends (twice the submap's keyframes on each side), not the published 40 keyframes: that
/// pause guards a descriptor's single check against a burst of false loops from one
/// ambiguous stretch, and every VSG loop has passed two (the landmark match, then the
/// registration).
pub fn vsg_loop_search(loops: &mut semreg::LoopClosureConfig) {
    loops.radius_per_travel = None;
    loops.max_candidates = usize::MAX;
    loops.top_k = 1;
    loops.fitness = VSG_FITNESS;
    loops.cooldown_keyframes = 2 * loops.submap_keyframes;
}

impl<B: FusedBackend> VsgScorer<B> {
    /// Loads the network saved at `stem` (the project's record); graphs with more nodes than
    /// the network takes are sampled with `seed` and the keyframe number.
    ///
    /// # Errors
    /// The checkpoint's errors naming the file; settings that do not check.
    pub fn load(stem: &Path, config: VsgConfig, seed: u64) -> anyhow::Result<VsgScorer<B>> {
        config.check()?;
        let device = Default::default();
        let (model, model_config) = checkpoint::load::<B>(stem, &device)?;
        Ok(VsgScorer {
            model,
            model_config,
            config,
            graphs: GraphConfig::default(),
            device,
            keyframes: Keyframes::new(),
            verified: BTreeMap::new(),
            seed,
        })
    }
}

impl<B: FusedBackend> LoopScorer for VsgScorer<B> {
    fn add_keyframe(&mut self, keyframe: usize, scan: &LabelledScan) -> semreg::Result<()> {
        self.keyframes.add(keyframe, || {
            let graph = build_graph(scan, &self.graphs, None);
            let input = frame_input(&graph, &self.model_config.encoder, keyframe, self.seed);
            let vector = self
                .model
                .encoder
                .encode(&[input], &self.model_config.encoder, 1, &self.device)
                .map_err(scorer_error)?
                .pop()
                .ok_or_else(|| scorer_error("the encoder returned no vector"))?;
            Ok(Described {
                signature: landmark_signature(&graph, &self.config.signature),
                graph,
                vector,
            })
        })
    }

    fn score(&mut self, query: usize, candidates: &[usize]) -> semreg::Result<Vec<f32>> {
        self.verified.clear();
        let q = self.keyframes.get(query)?;
        let ranked: Vec<f32> = candidates
            .iter()
            .map(|&c| {
                Ok(signature_similarity(
                    &q.signature,
                    &self.keyframes.get(c)?.signature,
                ))
            })
            .collect::<semreg::Result<_>>()?;
        let mut best: Vec<usize> = (0..candidates.len()).collect();
        best.sort_by(|&a, &b| ranked[b].total_cmp(&ranked[a]).then(a.cmp(&b)));
        best.truncate(self.config.top_k);
        let others = best
            .iter()
            .map(|&k| Ok(self.keyframes.get(candidates[k])?.vector.clone()))
            .collect::<semreg::Result<Vec<_>>>()?;
        let network = self
            .model
            .comparator
            .compare(&vec![q.vector.clone(); others.len()], &others, &self.device)
            .map_err(scorer_error)?;
        let mut scores = vec![0.0; candidates.len()];
        for (&k, net) in best.iter().zip(network) {
            let c = self.keyframes.get(candidates[k])?;
            let v = self
                .config
                .fuse(match_graphs(&q.graph, &c.graph, &self.config.matching), net);
            scores[k] = v.score;
            self.verified.insert(candidates[k], v);
        }
        Ok(scores)
    }

    fn initial_guess(&self, _query: usize, candidate: usize) -> Option<Iso3> {
        // The match moves the candidate's graph onto the query's: it is the candidate's
        // pose in the query's frame (its yaw, its translation and its height); the
        // registration wants the query's in the candidate's.
        let m = self.verified.get(&candidate)?.matching;
        let [x, y] = m.translation;
        let candidate_in_query = Iso3::from_parts(
            Translation3::new(f64::from(x), f64::from(y), f64::from(m.height)),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), f64::from(m.yaw)),
        );
        Some(candidate_in_query.inverse())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use semgraph::{Label, Scan};

    /// A street scan: poles (raw class 80) and trunks (71) on both sides, seen from `x`
    /// metres along it and `height` metres up, turned by `yaw` radians.
    fn street(x: f32, height: f32, yaw: f32) -> LabelledScan {
        let (s, c) = (-yaw).sin_cos();
        let mut scan = Scan::default();
        let mut labels = Vec::new();
        for k in 0..16 {
            let u = -40.0 + 6.0 * k as f32 + (k % 3) as f32 * 1.7;
            let v = if k % 2 == 0 {
                6.0 + (k % 5) as f32
            } else {
                -7.0 - (k % 4) as f32
            };
            let class = if k % 3 == 0 { 71 } else { 80 };
            for dz in 0..200 {
                let a = dz as f32 * 0.7;
                let (px, py) = (u - x + 0.15 * a.cos(), v + 0.15 * a.sin());
                scan.xyz.push([
                    c * px - s * py,
                    s * px + c * py,
                    -1.5 - height + 0.02 * dz as f32,
                ]);
                scan.remission.push(0.5);
                labels.push(Label::new(class, 0));
            }
        }
        LabelledScan {
            labels,
            scan,
            dropped_non_finite: 0,
        }
    }

    #[test]
    fn a_reversed_revisit_scores_high_and_hands_its_pose_to_the_registration() {
        let dir = tempfile::tempdir().unwrap();
        let stem = dir.path().join("model");
        let device = Default::default();
        let model_config = ModelConfig::paper();
        checkpoint::save(
            &model_config.init::<semgat::CpuBackend>(&device),
            &model_config,
            &stem,
        )
        .unwrap();
        let mut scorer =
            VsgScorer::<semgat::CpuBackend>::load(&stem, vsg_slam_config(), 0).unwrap();
        scorer.add_keyframe(0, &street(0.0, 0.0, 0.0)).unwrap();
        scorer.add_keyframe(1, &street(30.0, 0.0, 0.0)).unwrap();
        // Keyframe 2 is keyframe 0's place driven the other way, 1.5 m on.
        scorer
            .add_keyframe(2, &street(1.5, 0.0, std::f32::consts::PI))
            .unwrap();
        let scores = scorer.score(2, &[0, 1]).unwrap();
        assert!(scores[0] > 0.5 && scores[0] > scores[1] + 0.3, "{scores:?}");
        let guess = scorer.initial_guess(2, 0).unwrap();
        // Keyframe 2 sits 1.5 m along x in keyframe 0's frame, turned half a circle.
        let t = guess.translation.vector;
        assert!((t.x - 1.5).abs() < 0.2 && t.y.abs() < 0.2, "{guess:?}");
        assert!((guess.rotation.angle() - std::f64::consts::PI).abs() < 0.05);
        assert!(scorer.initial_guess(2, 1).is_none() || scores[1] < 0.2);
        // Keyframe 3 is the same seen from 2 m higher: the guess starts 2 m up.
        scorer
            .add_keyframe(3, &street(1.5, 2.0, std::f32::consts::PI))
            .unwrap();
        let scores = scorer.score(3, &[0, 1]).unwrap();
        assert!(scores[0] > 0.5, "{scores:?}");
        let up = scorer.initial_guess(3, 0).unwrap().translation.vector;
        assert!(
            (up.x - 1.5).abs() < 0.2 && (up.z - 2.0).abs() < 0.05,
            "{up:?}"
        );
    }
}
