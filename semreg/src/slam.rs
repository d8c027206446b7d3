//! The loop-closing SLAM run: odometry, keyframes in a pose graph, loop candidates scored,
//! verified by registration and added as robust edges, the graph optimised.

use crate::features::Features;
use crate::loop_closure::{
    LoopClosureConfig, LoopConstraint, LoopScorer, best_candidates, loop_candidates,
};
use crate::math::{Iso3, Mat6};
use crate::odometry::{Odometry, OdometryConfig, OdometryStep};
use crate::optimizer::{OptimizationReport, OptimizerConfig, optimize};
use crate::pose_graph::{EdgeKind, PoseEdge, PoseGraph, information};
use crate::registration::{Target, register};
use crate::semantics::ClassPolicy;
use crate::{Error, Result};
use semgraph::LabelledScan;

/// Settings of the SLAM run.
#[derive(Clone, Debug, PartialEq)]
pub struct SlamConfig {
    /// The odometry front-end.
    pub odometry: OdometryConfig,
    /// Loop detection and verification.
    pub loops: LoopClosureConfig,
    /// The pose-graph optimiser.
    pub optimizer: OptimizerConfig,
    /// Every n-th frame is a keyframe (a pose-graph node, described and queried).
    pub keyframe_every: usize,
    /// Information of odometry edges.
    pub odometry_information: Mat6,
    /// Information of loop edges.
    pub loop_information: Mat6,
}

impl Default for SlamConfig {
    /// Every frame a keyframe. Odometry edges: σ = 5 cm and 0.002 rad (0.11°) per step,
    /// a few times the error of one scan-to-map registration on simulated KITTI (about
    /// 1-2 cm and 0.05-0.1° against a map built from ground truth), so that the chain bends
    /// to a loop over hundreds of steps but one edge does not give way to a wrong loop. Loop
    /// edges: σ = 10 cm and 0.01 rad (the verification registers to a sparser submap after
    /// drift). ISC-LOAM's σ = 0.1 for every component, 0.1 rad (5.7°) of rotation per
    /// odometry step, let a single false loop bend the trajectory.
    fn default() -> Self {
        SlamConfig {
            odometry: OdometryConfig::default(),
            loops: LoopClosureConfig::default(),
            optimizer: OptimizerConfig::default(),
            keyframe_every: 1,
            odometry_information: information(0.05, 0.002),
            loop_information: information(0.1, 0.01),
        }
    }
}

/// What one scan did.
#[derive(Clone, Debug)]
pub struct SlamStep {
    /// The odometry step.
    pub odometry: OdometryStep,
    /// The loop it closed, if any.
    pub closed: Option<LoopConstraint>,
}

/// The outcome of a run.
#[derive(Clone, Debug)]
pub struct SlamResult {
    /// The frame number of each pose.
    pub frames: Vec<usize>,
    /// Odometry poses (frame of the first scan), one per frame.
    pub odometry: Vec<Iso3>,
    /// Loop-closed poses, one per frame.
    pub optimized: Vec<Iso3>,
    /// The accepted loops.
    pub loops: Vec<LoopConstraint>,
    /// Final kernel weight of each loop (1: fully trusted), in `loops` order.
    pub loop_weights: Vec<f64>,
    /// The optimised pose graph (one node per keyframe).
    pub graph: PoseGraph,
    /// Frame number of each graph node.
    pub keyframe_frames: Vec<usize>,
    /// The last optimisation.
    pub report: Option<OptimizationReport>,
    /// Frames whose odometry was low-confidence, with the reason.
    pub low_confidence: Vec<(usize, String)>,
}

struct Keyframe {
    frame: usize,
    /// Index of the frame in the run.
    index: usize,
    features: Features,
}

/// A SLAM run in progress; feed it scans in order with [`Slam::add_scan`].
pub struct Slam<'s> {
    config: SlamConfig,
    odometry: Odometry,
    scorer: &'s mut dyn LoopScorer,
    frames: Vec<usize>,
    keyframes: Vec<Keyframe>,
    graph: PoseGraph,
    travelled: Vec<f64>,
    loops: Vec<LoopConstraint>,
    cooldown: usize,
    report: Option<OptimizationReport>,
    low_confidence: Vec<(usize, String)>,
}

impl<'s> Slam<'s> {
    /// A run with `policy` for registration and `scorer` for loop candidates.
    pub fn new(
        config: SlamConfig,
        policy: ClassPolicy,
        scorer: &'s mut dyn LoopScorer,
    ) -> Slam<'s> {
        Slam {
            odometry: Odometry::new(config.odometry.clone(), policy),
            config,
            scorer,
            frames: Vec::new(),
            keyframes: Vec::new(),
            graph: PoseGraph::default(),
            travelled: Vec::new(),
            loops: Vec::new(),
            cooldown: 0,
            report: None,
            low_confidence: Vec::new(),
        }
    }

    /// Processes the next scan (frame number `frame`).
    ///
    /// # Errors
    /// Scorer errors ([`Error::Scorer`] too when it returns a score count other than the
    /// candidates'), and [`Error::Numerical`] when the pose graph or a loop's registration
    /// cannot be solved.
    pub fn add_scan(&mut self, frame: usize, scan: &LabelledScan) -> Result<SlamStep> {
        let index = self.frames.len();
        let step = self.odometry.step(scan);
        self.frames.push(frame);
        if let Some(reason) = &step.low_confidence {
            self.low_confidence.push((frame, reason.clone()));
        }
        let mut closed = None;
        if index.is_multiple_of(self.config.keyframe_every.max(1)) {
            self.add_keyframe(frame, index, &step)?;
            self.scorer.add_keyframe(self.keyframes.len() - 1, scan)?;
            closed = self.close_loop()?;
        }
        Ok(SlamStep {
            odometry: step,
            closed,
        })
    }

    /// Adds a graph node for the keyframe, chained to the previous one by odometry.
    fn add_keyframe(&mut self, frame: usize, index: usize, step: &OdometryStep) -> Result<()> {
        let odometry = self.odometry.poses();
        let (pose, travelled) = match self.keyframes.last() {
            None => (step.pose, 0.0),
            Some(previous) => {
                let relative = odometry[previous.index].inverse() * step.pose;
                let last = self.graph.poses.len() - 1;
                let path: f64 = odometry[previous.index..=index]
                    .windows(2)
                    .map(|w| (w[1].translation.vector - w[0].translation.vector).norm())
                    .sum();
                self.graph.poses.push(self.graph.poses[last] * relative);
                self.graph.add_edge(PoseEdge {
                    from: last,
                    to: last + 1,
                    measurement: relative,
                    information: self.config.odometry_information,
                    kind: EdgeKind::Odometry,
                })?;
                (self.graph.poses[last + 1], self.travelled[last] + path)
            }
        };
        if self.graph.poses.is_empty() {
            self.graph.poses.push(pose);
        }
        self.travelled.push(travelled);
        self.keyframes.push(Keyframe {
            frame,
            index,
            features: step.features.clone(),
        });
        Ok(())
    }

    /// Looks for, verifies and adds a loop for the newest keyframe.
    fn close_loop(&mut self) -> Result<Option<LoopConstraint>> {
        if self.cooldown > 0 {
            self.cooldown -= 1;
            return Ok(None);
        }
        let query = self.keyframes.len() - 1;
        let positions: Vec<[f64; 3]> = self
            .graph
            .poses
            .iter()
            .map(|p| p.translation.vector.into())
            .collect();
        let candidates = loop_candidates(query, &positions, &self.travelled, &self.config.loops);
        if candidates.is_empty() {
            return Ok(None);
        }
        let scores = self.scorer.score(query, &candidates)?;
        if scores.len() != candidates.len() {
            return Err(Error::Scorer(format!(
                "{} scores for {} loop candidates of keyframe {query}",
                scores.len(),
                candidates.len()
            )));
        }
        for (matched, score) in best_candidates(&candidates, &scores, &self.config.loops) {
            if let Some(constraint) = self.verify(query, matched, score)? {
                self.graph.add_edge(PoseEdge {
                    from: matched,
                    to: query,
                    measurement: constraint.relative,
                    information: self.config.loop_information,
                    kind: EdgeKind::Loop,
                })?;
                self.loops.push(constraint);
                self.report = Some(optimize(&mut self.graph, &self.config.optimizer)?);
                self.cooldown = self.config.loops.cooldown_keyframes;
                return Ok(Some(constraint));
            }
        }
        Ok(None)
    }

    /// Registers the query keyframe to a submap around the match; the constraint when the
    /// fitness passes (too few correspondences is a rejection, like a poor fitness).
    fn verify(&self, query: usize, matched: usize, score: f32) -> Result<Option<LoopConstraint>> {
        let poses = &self.graph.poses;
        let around = self.config.loops.submap_keyframes;
        let mut submap = Features::default();
        for n in matched.saturating_sub(around)..=(matched + around).min(query - 1) {
            let relative = poses[matched].inverse() * poses[n];
            submap.extend(&self.keyframes[n].features.transformed(&relative));
        }
        let initial = self
            .scorer
            .initial_guess(query, matched)
            .unwrap_or_else(|| poses[matched].inverse() * poses[query]);
        let registration = match register(
            &self.keyframes[query].features,
            &Target::new(&submap),
            self.odometry.policy(),
            &initial,
            &self.config.loops.registration,
        ) {
            Ok(registration) => registration,
            Err(Error::TooFewCorrespondences { .. }) => return Ok(None),
            Err(e) => return Err(e),
        };
        Ok(self
            .config
            .loops
            .fitness
            .accepts(&registration.fitness)
            .then(|| LoopConstraint {
                query_frame: self.keyframes[query].frame,
                match_frame: self.keyframes[matched].frame,
                score,
                fitness: registration.fitness,
                relative: registration.pose,
            }))
    }

    /// Ends the run: a final optimisation and every frame's loop-closed pose (a frame
    /// between keyframes follows its keyframe by odometry).
    ///
    /// # Errors
    /// [`crate::Error::Numerical`] when the pose graph cannot be solved.
    pub fn finish(mut self) -> Result<SlamResult> {
        if !self.loops.is_empty() {
            self.report = Some(optimize(&mut self.graph, &self.config.optimizer)?);
        }
        let odometry = self.odometry.poses().to_vec();
        let mut optimized = Vec::with_capacity(odometry.len());
        let mut node = 0;
        for (index, pose) in odometry.iter().enumerate() {
            while node + 1 < self.keyframes.len() && self.keyframes[node + 1].index <= index {
                node += 1;
            }
            let key = &self.keyframes[node];
            optimized.push(self.graph.poses[node] * odometry[key.index].inverse() * pose);
        }
        let loop_weights = self
            .report
            .as_ref()
            .map(|r| r.loop_weights.clone())
            .unwrap_or_default();
        Ok(SlamResult {
            frames: self.frames,
            odometry,
            optimized,
            loops: self.loops,
            loop_weights,
            graph: self.graph,
            keyframe_frames: self.keyframes.iter().map(|k| k.frame).collect(),
            report: self.report,
            low_confidence: self.low_confidence,
        })
    }
}
