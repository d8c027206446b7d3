//! The paper's protocol on one sequence: every graph is encoded once, each labelled pair is
//! scored from the cached graph vectors, and the scores give a precision-recall curve.

use crate::precision_recall::{PrCurve, PrPoint};
use crate::{Error, Result};
use burn::prelude::Backend;
use semgat::{Comparator, Encoder, EncoderConfig};
use semgraph::pairs::LabelledPair;
use semgraph::{InputConfig, ModelInput, SemanticGraph};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Graphs encoded per forward pass.
const ENCODE_BATCH: usize = 64;
/// Pairs compared per forward pass.
const COMPARE_BATCH: usize = 4096;

/// How one detector did on a sequence's labelled pairs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PairEvaluation {
    /// Revisit pairs.
    pub positives: usize,
    /// Non-revisit pairs.
    pub negatives: usize,
    /// Best F1 over all thresholds.
    pub max_f1: f64,
    /// Average precision.
    pub average_precision: f64,
    /// The operating point of the best F1.
    pub best: Option<PrPoint>,
}

impl PairEvaluation {
    /// Evaluates `scores` (one per pair, higher: more likely a revisit) against the pairs'
    /// labels.
    pub fn new(pairs: &[LabelledPair], scores: &[f64]) -> PairEvaluation {
        let labels: Vec<bool> = pairs.iter().map(|p| p.positive).collect();
        let curve = PrCurve::new(scores, &labels);
        let positives = labels.iter().filter(|l| **l).count();
        PairEvaluation {
            positives,
            negatives: labels.len() - positives,
            max_f1: curve.max_f1(),
            average_precision: curve.average_precision(),
            best: curve.best_point(),
        }
    }
}

/// The model input of a frame's graph; graphs with more nodes than the model takes are
/// sampled with a seed derived from `seed` and the frame, so every run sees the same nodes.
pub fn frame_input(
    graph: &SemanticGraph,
    config: &EncoderConfig,
    frame: usize,
    seed: u64,
) -> ModelInput {
    let input = InputConfig {
        node_num: config.node_num,
        num_classes: config.num_classes,
    };
    ModelInput::from_graph(
        graph,
        &input,
        seed ^ (frame as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15),
    )
}

/// Encodes the graph of every frame the pairs use, once each.
///
/// # Errors
/// [`Error::MissingGraph`] when a pair names a frame without a graph; network errors.
pub fn encode_pair_frames<B: Backend>(
    encoder: &Encoder<B>,
    config: &EncoderConfig,
    graphs: &BTreeMap<usize, SemanticGraph>,
    pairs: &[LabelledPair],
    seed: u64,
    device: &B::Device,
) -> Result<BTreeMap<usize, Vec<f32>>> {
    let mut frames: Vec<usize> = pairs.iter().flat_map(|p| [p.i, p.j]).collect();
    frames.sort_unstable();
    frames.dedup();
    let mut inputs = Vec::with_capacity(frames.len());
    for &frame in &frames {
        let Some(graph) = graphs.get(&frame) else {
            let p = pairs.iter().find(|p| p.i == frame || p.j == frame).copied();
            let (i, j) = p.map_or((frame, frame), |p| (p.i, p.j));
            return Err(Error::MissingGraph {
                i,
                j,
                missing: frame,
            });
        };
        inputs.push(frame_input(graph, config, frame, seed));
    }
    let vectors = encoder.encode(&inputs, config, ENCODE_BATCH, device)?;
    Ok(frames.into_iter().zip(vectors).collect())
}

/// Scores each pair from cached graph vectors.
///
/// # Errors
/// [`Error::MissingGraph`] when a pair's frame has no vector; network errors.
pub fn score_cached_pairs<B: Backend>(
    comparator: &Comparator<B>,
    vectors: &BTreeMap<usize, Vec<f32>>,
    pairs: &[LabelledPair],
    device: &B::Device,
) -> Result<Vec<f64>> {
    let mut scores = Vec::with_capacity(pairs.len());
    for chunk in pairs.chunks(COMPARE_BATCH) {
        let lookup = |p: &LabelledPair, f: usize| {
            vectors.get(&f).cloned().ok_or(Error::MissingGraph {
                i: p.i,
                j: p.j,
                missing: f,
            })
        };
        let e1 = chunk
            .iter()
            .map(|p| lookup(p, p.i))
            .collect::<Result<Vec<_>>>()?;
        let e2 = chunk
            .iter()
            .map(|p| lookup(p, p.j))
            .collect::<Result<Vec<_>>>()?;
        scores.extend(
            comparator
                .compare(&e1, &e2, device)?
                .into_iter()
                .map(f64::from),
        );
    }
    Ok(scores)
}

#[cfg(test)]
mod tests {
    use super::*;
    use semgat::{CpuBackend, ModelConfig};
    use semgraph::graph_file::graph_from_json_str;
    use std::path::Path;

    fn pair(i: usize, j: usize, positive: bool) -> LabelledPair {
        LabelledPair {
            i,
            j,
            positive,
            distance: if positive { 1.0 } else { 30.0 },
        }
    }

    #[test]
    fn evaluation_counts_and_scores() {
        let pairs = [pair(0, 1, true), pair(0, 2, false), pair(1, 2, false)];
        let e = PairEvaluation::new(&pairs, &[0.9, 0.2, 0.4]);
        assert_eq!((e.positives, e.negatives), (1, 2));
        assert_eq!(e.max_f1, 1.0);
        assert_eq!(e.best.map(|b| b.threshold), Some(0.9));
    }

    #[test]
    fn cached_scores_equal_a_direct_comparison_and_missing_frames_are_named() {
        let device = Default::default();
        let config = ModelConfig::paper();
        let model = config.init::<CpuBackend>(&device);
        let graph = |x: f64| {
            let text = format!(
                r#"{{"nodes": [0, 5, 7], "centers": [[{x}, 1, 0], [3, -2, 1], [-4, 6, 0.5]]}}"#
            );
            graph_from_json_str(Path::new("g.json"), &text).unwrap()
        };
        let graphs: BTreeMap<usize, SemanticGraph> =
            [(0, graph(1.0)), (1, graph(1.2)), (2, graph(9.0))].into();
        let pairs = [pair(0, 1, true), pair(0, 2, false)];
        let vectors =
            encode_pair_frames(&model.encoder, &config.encoder, &graphs, &pairs, 0, &device)
                .unwrap();
        assert_eq!(vectors.len(), 3);
        let scores = score_cached_pairs(&model.comparator, &vectors, &pairs, &device).unwrap();
        let direct = model
            .comparator
            .compare(&[vectors[&0].clone()], &[vectors[&2].clone()], &device)
            .unwrap();
        assert!((scores[1] - f64::from(direct[0])).abs() < 1e-6);
        let err = encode_pair_frames(
            &model.encoder,
            &config.encoder,
            &graphs,
            &[pair(0, 7, false)],
            0,
            &device,
        )
        .unwrap_err();
        assert!(
            matches!(err, Error::MissingGraph { missing: 7, .. }),
            "{err}"
        );
    }
}
