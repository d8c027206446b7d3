//! Scoring pairs with a network, the paper's protocol: every graph a pair list uses is
//! encoded once, and each pair is scored from the cached graph vectors.

use anyhow::{Context, bail};
use semeval::retrieval::{RetrievalProtocol, Retrieved};
use semeval::{check_pair_frames, missing_frame, pair_frames};
use semgat::FusedBackend;
use semgat::inference::load_checkpoint;
use semgat::{EncoderConfig, Model, ModelConfig, ModelKind};
use semgraph::pairs::LabelledPair;
use semgraph::{InputConfig, ModelInput, SemanticGraph};
use std::collections::BTreeMap;
use std::path::Path;

/// Graphs encoded per forward pass.
const ENCODE_BATCH: usize = 64;
/// Pairs compared per forward pass.
const COMPARE_BATCH: usize = 4096;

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
    ModelInput::from_graph(graph, &input, semeval::frame_seed(seed, frame))
}

/// A model ready to score pairs of graphs.
pub struct NetworkScorer<'a, B: FusedBackend> {
    /// The network.
    pub model: &'a Model<B>,
    /// Its configuration.
    pub config: &'a ModelConfig,
    /// Seed of the node sampling of graphs larger than the model's input.
    pub seed: u64,
    /// Where the network runs.
    pub device: &'a B::Device,
}

impl<B: FusedBackend> NetworkScorer<'_, B> {
    /// Scores every pair: each graph is encoded once ([`NetworkScorer::encode_pair_frames`]),
    /// then the pairs are compared from the cache ([`NetworkScorer::score_cached_pairs`]).
    ///
    /// # Errors
    /// As those two.
    pub fn score(
        &self,
        graphs: &BTreeMap<usize, SemanticGraph>,
        source: &str,
        pairs: &[LabelledPair],
        progress: &dyn Fn(usize, usize),
    ) -> anyhow::Result<Vec<f64>> {
        let vectors = self.encode_pair_frames(graphs, source, pairs, progress)?;
        self.score_cached_pairs(&vectors, source, pairs)
    }

    /// Encodes the graph of every frame the pairs use, once each, calling `progress(done,
    /// total)` after each batch; `source` names the pairs in errors.
    ///
    /// # Errors
    /// [`semeval::Error::MissingFrame`] when a pair names a frame without a graph; network
    /// errors.
    pub fn encode_pair_frames(
        &self,
        graphs: &BTreeMap<usize, SemanticGraph>,
        source: &str,
        pairs: &[LabelledPair],
        progress: &dyn Fn(usize, usize),
    ) -> anyhow::Result<BTreeMap<usize, Vec<f32>>> {
        check_pair_frames(source, pairs, |frame| {
            (!graphs.contains_key(&frame)).then(|| "it has no graph".to_string())
        })?;
        self.encode_frames(graphs, &pair_frames(pairs), progress)
    }

    /// Encodes the graphs of `frames` (each must have one), once each, calling
    /// `progress(done, total)` after each batch.
    ///
    /// # Errors
    /// A frame without a graph, or whose graph has a node class beyond the model's; network
    /// errors.
    pub fn encode_frames(
        &self,
        graphs: &BTreeMap<usize, SemanticGraph>,
        frames: &[usize],
        progress: &dyn Fn(usize, usize),
    ) -> anyhow::Result<BTreeMap<usize, Vec<f32>>> {
        let config = &self.config.encoder;
        let mut vectors = BTreeMap::new();
        for chunk in frames.chunks(ENCODE_BATCH) {
            let inputs = chunk
                .iter()
                .map(|f| {
                    let graph = graphs
                        .get(f)
                        .with_context(|| format!("frame {f} has no graph"))?;
                    let source = format!("the graph of frame {f}");
                    config.input_config().check_graph(graph, &source)?;
                    Ok(frame_input(graph, config, *f, self.seed))
                })
                .collect::<anyhow::Result<Vec<ModelInput>>>()?;
            let encoded = self
                .model
                .encoder
                .encode(&inputs, config, ENCODE_BATCH, self.device)?;
            if encoded.len() != chunk.len() {
                bail!("{} graph vectors for {} graphs", encoded.len(), chunk.len());
            }
            vectors.extend(chunk.iter().copied().zip(encoded));
            progress(vectors.len(), frames.len());
        }
        Ok(vectors)
    }

    /// The retrieval run of cached graph vectors: every frame of `vectors` queries its
    /// stored frames under `protocol`, scored by the host comparator (one query against
    /// every stored vector, [`semgat::HostComparator`]), the query the first of each pair
    /// (as a SLAM system scores a new scan against its map); `source` names the sequence.
    ///
    /// # Errors
    /// Network errors; those of [`RetrievalProtocol::retrieve`].
    pub fn retrieve_cached(
        &self,
        vectors: &BTreeMap<usize, Vec<f32>>,
        source: &str,
        protocol: &RetrievalProtocol,
    ) -> anyhow::Result<Vec<Retrieved>> {
        let frames: Vec<usize> = vectors.keys().copied().collect();
        let rows: Vec<Vec<f32>> = vectors.values().cloned().collect();
        let comparator = &self.model.comparator;
        let db = comparator.prepare_host(&rows, self.device)?;
        let host = comparator.to_host()?;
        Ok(protocol.retrieve(source, &frames, |query, stored| {
            let index = frames.partition_point(|&f| f < query);
            let to_eval = |e: semgat::Error| semeval::Error::Config(format!("{source}: {e}"));
            let q = host.query(&db, index).map_err(to_eval)?;
            let mut scores = vec![0.0f32; db.len()];
            host.score_into(&q, &db, &mut scores).map_err(to_eval)?;
            // The stored frames are the first frames of the sequence.
            Ok(scores[..stored.len()]
                .iter()
                .map(|&s| f64::from(s))
                .collect())
        })?)
    }

    /// Scores each pair from cached graph vectors; `source` names the pairs in errors.
    ///
    /// # Errors
    /// [`semeval::Error::MissingFrame`] when a pair's frame has no vector; network errors.
    pub fn score_cached_pairs(
        &self,
        vectors: &BTreeMap<usize, Vec<f32>>,
        source: &str,
        pairs: &[LabelledPair],
    ) -> anyhow::Result<Vec<f64>> {
        let mut scores = Vec::with_capacity(pairs.len());
        for chunk in pairs.chunks(COMPARE_BATCH) {
            let lookup = |p: &LabelledPair, f: usize| {
                vectors
                    .get(&f)
                    .cloned()
                    .ok_or_else(|| missing_frame(source, p, f, "it has no graph vector".into()))
            };
            let e1 = chunk
                .iter()
                .map(|p| lookup(p, p.i))
                .collect::<semeval::Result<Vec<_>>>()?;
            let e2 = chunk
                .iter()
                .map(|p| lookup(p, p.j))
                .collect::<semeval::Result<Vec<_>>>()?;
            let compared = self.model.comparator.compare(&e1, &e2, self.device)?;
            if compared.len() != chunk.len() {
                bail!("{} scores for {} pairs", compared.len(), chunk.len());
            }
            scores.extend(compared.into_iter().map(f64::from));
        }
        Ok(scores)
    }
}

/// Loads a checkpoint: the project's own record (`stem.mpk` beside its `stem.json`
/// configuration) or a released PyTorch file (`.pth`, `.pt`) of the published model `kind`.
/// Without `kind`, a PyTorch file is tried as the paper's model, then as SGPR.
///
/// # Errors
/// The checkpoint's own errors (a missing or unexpected key names a checkpoint of another
/// model); a record whose configuration is not the published `kind` it was asked for.
pub fn load_model<B: FusedBackend>(
    checkpoint: &Path,
    kind: Option<ModelKind>,
    device: &B::Device,
) -> anyhow::Result<(Model<B>, ModelConfig)> {
    let is_pytorch = matches!(
        checkpoint.extension().and_then(|e| e.to_str()),
        Some("pth" | "pt")
    );
    if !is_pytorch {
        let (model, config) = load_checkpoint::<B>(ModelKind::Slc, checkpoint, device)?;
        if let Some(kind) = kind
            && config.to_string() != ModelConfig::of(kind).to_string()
        {
            bail!(
                "{}: the record holds another model than the published {kind:?} (leave out \
                 --model to use the record's own configuration)",
                checkpoint.display()
            );
        }
        return Ok((model, config));
    }
    match kind {
        Some(kind) => Ok(load_checkpoint::<B>(kind, checkpoint, device)?),
        None => load_checkpoint::<B>(ModelKind::Slc, checkpoint, device).or_else(|slc| {
            load_checkpoint::<B>(ModelKind::Sgpr, checkpoint, device).with_context(|| {
                format!(
                    "{} is neither the paper's model ({slc}) nor SGPR; name it with --model",
                    checkpoint.display()
                )
            })
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use semgat::CpuBackend;
    use semgraph::graph_file::graph_from_json_str;

    fn pair(i: usize, j: usize, positive: bool) -> LabelledPair {
        LabelledPair {
            i,
            j,
            positive,
            distance: if positive { 1.0 } else { 30.0 },
        }
    }

    fn graph(x: f64) -> SemanticGraph {
        let text = format!(
            r#"{{"nodes": [0, 5, 7], "centers": [[{x}, 1, 0], [3, -2, 1], [-4, 6, 0.5]]}}"#
        );
        graph_from_json_str(Path::new("g.json"), &text).unwrap()
    }

    /// Runs `test` with an untrained paper's model.
    fn with_paper_scorer(test: impl FnOnce(&NetworkScorer<'_, CpuBackend>)) {
        let device = Default::default();
        let config = ModelConfig::paper();
        let model = config.init::<CpuBackend>(&device);
        test(&NetworkScorer {
            model: &model,
            config: &config,
            seed: 0,
            device: &device,
        });
    }

    #[test]
    fn cached_scores_equal_scoring_each_pair_from_scratch() {
        with_paper_scorer(|scorer| {
            let (model, config, device) = (scorer.model, scorer.config, scorer.device);
            let graphs: BTreeMap<usize, SemanticGraph> =
                [(0, graph(1.0)), (1, graph(1.2)), (2, graph(9.0))].into();
            let pairs = [pair(0, 1, true), pair(0, 2, false), pair(2, 1, false)];
            let calls = std::cell::Cell::new(0);
            let cached = scorer
                .score(&graphs, "p", &pairs, &|done, total| {
                    calls.set(calls.get() + 1);
                    assert_eq!((done, total), (3, 3));
                })
                .unwrap();
            assert_eq!(calls.get(), 1);
            // The oracle: the whole model on each pair, both graphs encoded afresh.
            let inputs: Vec<(ModelInput, ModelInput)> = pairs
                .iter()
                .map(|p| {
                    (
                        frame_input(&graphs[&p.i], &config.encoder, p.i, 0),
                        frame_input(&graphs[&p.j], &config.encoder, p.j, 0),
                    )
                })
                .collect();
            let direct = semgat::score_pairs(model, config, &inputs, 1, device).unwrap();
            assert_eq!(cached.len(), direct.scores.len());
            for (c, d) in cached.iter().zip(&direct.scores) {
                assert!((c - f64::from(*d)).abs() < 1e-5, "{cached:?} vs {direct:?}");
            }
        });
    }

    #[test]
    fn a_retrieval_run_scores_each_query_first_as_the_pairs_would() {
        with_paper_scorer(|scorer| {
            let graphs: BTreeMap<usize, SemanticGraph> =
                (0..6).map(|f| (f, graph(f as f64 * 1.5))).collect();
            let frames: Vec<usize> = graphs.keys().copied().collect();
            let vectors = scorer.encode_frames(&graphs, &frames, &|_, _| {}).unwrap();
            let protocol = RetrievalProtocol {
                min_frame_gap: 2,
                top_k: 3,
                ..Default::default()
            };
            let retrieved = scorer.retrieve_cached(&vectors, "line", &protocol).unwrap();
            assert_eq!(
                retrieved.iter().map(|r| r.query).collect::<Vec<_>>(),
                [2, 3, 4, 5]
            );
            for r in &retrieved {
                let pairs: Vec<LabelledPair> = r
                    .candidates
                    .iter()
                    .map(|c| pair(r.query, c.frame, false))
                    .collect();
                let direct = scorer.score_cached_pairs(&vectors, "line", &pairs).unwrap();
                for (c, d) in r.candidates.iter().zip(direct) {
                    assert!(
                        (c.score - d).abs() < 1e-5,
                        "query {}: {c:?} against {d}",
                        r.query
                    );
                }
            }
        });
    }

    #[test]
    fn missing_frames_are_named() {
        with_paper_scorer(|scorer| {
            let graphs: BTreeMap<usize, SemanticGraph> = [(0, graph(1.0))].into();
            let err = scorer
                .score(&graphs, "08.txt", &[pair(0, 7, false)], &|_, _| {})
                .unwrap_err();
            assert_eq!(
                err.to_string(),
                "08.txt: pair (0, 7) names frame 7, but it has no graph"
            );
            let err = scorer
                .score_cached_pairs(&BTreeMap::new(), "08.txt", &[pair(3, 4, true)])
                .unwrap_err();
            assert!(err.downcast_ref::<semeval::Error>().is_some(), "{err}");
        });
    }
}
