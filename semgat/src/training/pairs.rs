//! Labelled pairs of semantic graphs: what training draws from and validation scores.

use crate::{Error, Result};
use semgraph::SemanticGraph;
use semgraph::batch::graph_path;
use semgraph::graph_file::read_graph;
use semgraph::pairs::LabelledPair;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::hash::{Hash, Hasher};
use std::path::Path;

/// One labelled pair, as indices into [`GraphPairs::graphs`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct GraphPair {
    /// The first graph.
    pub first: usize,
    /// The second graph.
    pub second: usize,
    /// Whether the pair is a revisit.
    pub positive: bool,
}

/// Graphs and the labelled pairs between them; a graph used by several pairs is stored once.
/// Graphs are kept whole: training lays them out (and subsamples them) anew at every draw.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct GraphPairs {
    graphs: Vec<SemanticGraph>,
    /// Where each graph came from (its file), for errors.
    sources: Vec<String>,
    pairs: Vec<GraphPair>,
}

impl GraphPairs {
    /// An empty set.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a graph and returns its index.
    pub fn push_graph(&mut self, graph: SemanticGraph) -> usize {
        let source = format!("graph {}", self.graphs.len());
        self.push_graph_from(graph, source)
    }

    /// Adds a graph read from `source` (its file, named in errors) and returns its index.
    fn push_graph_from(&mut self, graph: SemanticGraph, source: String) -> usize {
        self.graphs.push(graph);
        self.sources.push(source);
        self.graphs.len() - 1
    }

    /// Adds a pair of graphs already added.
    ///
    /// # Errors
    /// [`Error::Input`] when the pair names a graph index that is not there.
    pub fn push_pair(&mut self, pair: GraphPair) -> Result<()> {
        let n = self.graphs.len();
        if pair.first >= n || pair.second >= n {
            return Err(Error::Input(format!(
                "pair ({}, {}) names a graph beyond the {n} added",
                pair.first, pair.second
            )));
        }
        self.pairs.push(pair);
        Ok(())
    }

    /// Adds the labelled `pairs` of sequence `sequence`, reading each frame's graph once from
    /// `graphs/NN/NNNNNN.json` (the layout of [`semgraph::batch::graph_path`]); `list` names
    /// where the pairs came from, for errors.
    ///
    /// # Errors
    /// [`Error::MissingGraph`] naming the pair and the graph file when a frame has no graph;
    /// the reader's error naming the file when a graph cannot be read.
    pub fn add_sequence(
        &mut self,
        graphs: &Path,
        sequence: &str,
        pairs: &[LabelledPair],
        list: &str,
    ) -> Result<()> {
        let mut index: BTreeMap<usize, usize> = BTreeMap::new();
        for p in pairs {
            for frame in [p.i, p.j] {
                if index.contains_key(&frame) {
                    continue;
                }
                let path = graph_path(graphs, sequence, frame);
                if !path.is_file() {
                    return Err(Error::MissingGraph {
                        list: list.to_string(),
                        i: p.i,
                        j: p.j,
                        graph: path,
                    });
                }
                let graph = read_graph(&path)?;
                index.insert(
                    frame,
                    self.push_graph_from(graph, path.display().to_string()),
                );
            }
            self.pairs.push(GraphPair {
                first: index[&p.i],
                second: index[&p.j],
                positive: p.positive,
            });
        }
        Ok(())
    }

    /// `count` pairs over `graphs` seeded random graphs of `nodes` nodes
    /// ([`semgraph::synthetic::random_graphs`]): pair `i` joins graphs `2i` and `2i + 1`
    /// (modulo `graphs`), every other pair labelled a revisit. A workload for throughput and
    /// memory measurements; the labels carry no signal.
    pub fn random(count: usize, graphs: usize, nodes: usize, seed: u64) -> Self {
        let graphs = graphs.max(1);
        let pairs = (0..count)
            .map(|i| GraphPair {
                first: (2 * i) % graphs,
                second: (2 * i + 1) % graphs,
                positive: i % 2 == 0,
            })
            .collect();
        GraphPairs {
            graphs: semgraph::synthetic::random_graphs(graphs, nodes, seed),
            sources: (0..graphs).map(|i| format!("random graph {i}")).collect(),
            pairs,
        }
    }

    /// The graphs.
    pub fn graphs(&self) -> &[SemanticGraph] {
        &self.graphs
    }

    /// Where each graph came from (its file, or `graph N` for one pushed directly), in
    /// graph order.
    pub fn sources(&self) -> &[String] {
        &self.sources
    }

    /// The labelled pairs.
    pub fn pairs(&self) -> &[GraphPair] {
        &self.pairs
    }

    /// Number of pairs.
    pub fn len(&self) -> usize {
        self.pairs.len()
    }

    /// Whether there is no pair.
    pub fn is_empty(&self) -> bool {
        self.pairs.is_empty()
    }

    /// Number of revisit pairs.
    pub fn positives(&self) -> usize {
        self.pairs.iter().filter(|p| p.positive).count()
    }

    /// The pairs' labels, in order.
    pub fn labels(&self) -> Vec<bool> {
        self.pairs.iter().map(|p| p.positive).collect()
    }

    /// A hash of the pairs and of every graph value the networks read (classes, centroids,
    /// boxes, descriptors): a resumed run checks that it trains on the same data.
    pub fn fingerprint(&self) -> u64 {
        let mut h = rustc_hash::FxHasher::default();
        self.pairs.hash(&mut h);
        for g in &self.graphs {
            g.nodes.len().hash(&mut h);
            for node in &g.nodes {
                node.class.hash(&mut h);
                let bbox = node.bbox_channels();
                let floats = node.centroid.iter().chain(&bbox);
                floats.for_each(|v| v.to_bits().hash(&mut h));
                if let Some(d) = &node.descriptor {
                    d.iter().for_each(|v| v.to_bits().hash(&mut h));
                }
            }
        }
        h.finish()
    }
}
