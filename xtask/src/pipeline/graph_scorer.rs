//! The paper's loop scorer for the SLAM run: each keyframe's semantic graph encoded once by
//! the graph-attention encoder, candidates compared by the comparison head.

use super::keyframes::{Keyframes, scorer_error};
use super::network::frame_input;
use semgat::FusedBackend;
use semgat::{Model, ModelConfig, ModelKind};
use semgraph::{GraphConfig, LabelledScan, build_graph};
use semreg::LoopScorer;
use std::path::Path;

/// A [`LoopScorer`] on a released checkpoint (or the project's own record).
pub struct GraphScorer<B: FusedBackend> {
    model: Model<B>,
    config: ModelConfig,
    graphs: GraphConfig,
    device: B::Device,
    vectors: Keyframes<Vec<f32>>,
    seed: u64,
}

impl<B: FusedBackend> GraphScorer<B> {
    /// Loads the model of `kind` from `checkpoint`; graphs with more nodes than the model
    /// takes are sampled with `seed` and the keyframe number.
    pub fn load(kind: ModelKind, checkpoint: &Path, seed: u64) -> anyhow::Result<GraphScorer<B>> {
        let device = Default::default();
        let (model, config) = semgat::inference::load_checkpoint::<B>(kind, checkpoint, &device)?;
        Ok(GraphScorer {
            model,
            config,
            graphs: GraphConfig::default(),
            device,
            vectors: Keyframes::new(),
            seed,
        })
    }
}

impl<B: FusedBackend> LoopScorer for GraphScorer<B> {
    fn add_keyframe(&mut self, keyframe: usize, scan: &LabelledScan) -> semreg::Result<()> {
        self.vectors.add(keyframe, || {
            let graph = build_graph(scan, &self.graphs, None);
            let input = frame_input(&graph, &self.config.encoder, keyframe, self.seed);
            let mut vectors = self
                .model
                .encoder
                .encode(&[input], &self.config.encoder, 1, &self.device)
                .map_err(scorer_error)?;
            vectors
                .pop()
                .ok_or_else(|| scorer_error("the encoder returned no vector"))
        })
    }

    fn score(&mut self, query: usize, candidates: &[usize]) -> semreg::Result<Vec<f32>> {
        let q = self.vectors.get(query)?;
        let e1 = vec![q.clone(); candidates.len()];
        let e2 = candidates
            .iter()
            .map(|&c| self.vectors.get(c).cloned())
            .collect::<semreg::Result<Vec<_>>>()?;
        self.model
            .comparator
            .compare(&e1, &e2, &self.device)
            .map_err(scorer_error)
    }
}
