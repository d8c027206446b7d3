//! The networks' fixed-size input: at most `node_num` nodes, zero-padded, as channel rows.

use crate::graph::SemanticGraph;
use crate::{Error, Result};
use rand::SeedableRng;
use rand::seq::index::sample;

/// Number of bbox channels (`[x_lo, x_hi, y_lo, y_hi, z_lo, z_hi]`).
pub const BBOX_CHANNELS: usize = 6;
/// Number of centroid channels (x, y, z).
pub const CENTROID_CHANNELS: usize = 3;

/// How a graph is laid out as model input.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InputConfig {
    /// Node columns; larger graphs are sampled down, smaller ones zero-padded.
    pub node_num: usize,
    /// Number of node classes (length of the one-hot channels).
    pub num_classes: usize,
}

impl InputConfig {
    /// Checks that every node class of `graph` has its one-hot row in this layout (a class
    /// beyond it would be laid out as no class at all); `source` names the graph in errors.
    ///
    /// # Errors
    /// [`Error::Invalid`] naming `source` and the first node whose class is out of range.
    ///
    /// ```
    /// use semgraph::{InputConfig, Node, SemanticGraph};
    /// let graph = SemanticGraph {
    ///     nodes: vec![Node::centred_box(12, [0.0; 3], [1.0; 3], 10)],
    ///     ..SemanticGraph::default()
    /// };
    /// let err = InputConfig::default().check_graph(&graph, "g.json").unwrap_err();
    /// assert!(err.to_string().contains("g.json: node 0 has class 12"));
    /// ```
    pub fn check_graph(&self, graph: &SemanticGraph, source: &str) -> Result<()> {
        match graph
            .nodes
            .iter()
            .position(|n| usize::from(n.class) >= self.num_classes)
        {
            None => Ok(()),
            Some(i) => Err(Error::invalid(
                source,
                format!(
                    "node {i} has class {}, beyond the model's {} node classes (0 to {})",
                    graph.nodes[i].class,
                    self.num_classes,
                    self.num_classes.saturating_sub(1)
                ),
            )),
        }
    }
}

impl Default for InputConfig {
    /// 50 nodes and the 12 SemanticKITTI node classes, as the paper.
    fn default() -> Self {
        InputConfig {
            node_num: 50,
            num_classes: 12,
        }
    }
}

/// One graph as the networks' input, each channel a row of `node_num` values
/// (the layout `[channels, node_num]` of the released code).
#[derive(Clone, Debug, PartialEq)]
pub struct ModelInput {
    /// Columns per row.
    pub node_num: usize,
    /// Columns holding a real node; the rest are zero.
    pub valid: usize,
    /// `[6, node_num]`: x_lo, x_hi, y_lo, y_hi, z_lo, z_hi rows.
    pub bbox: Vec<f32>,
    /// `[3, node_num]`: x, y, z rows.
    pub centroid: Vec<f32>,
    /// `[num_classes, node_num]`: one-hot class rows.
    pub one_hot: Vec<f32>,
    /// `[descriptor_len, node_num]` when every kept node has a descriptor (FPFH ablation).
    pub descriptor: Option<Vec<f32>>,
}

impl ModelInput {
    /// Lays out `graph` for the networks. When the graph has more than `node_num` nodes,
    /// `node_num` of them are drawn at random with `seed`, keeping their original order.
    /// Classes outside `num_classes` leave their one-hot column empty.
    ///
    /// ```
    /// use semgraph::{InputConfig, ModelInput, SemanticGraph};
    /// let input = ModelInput::from_graph(&SemanticGraph::default(), &InputConfig::default(), 0);
    /// assert_eq!((input.valid, input.bbox.len(), input.one_hot.len()), (0, 6 * 50, 12 * 50));
    /// ```
    pub fn from_graph(graph: &SemanticGraph, config: &InputConfig, seed: u64) -> ModelInput {
        let n = config.node_num;
        let kept = sample_nodes(graph.nodes.len(), n, seed);
        let mut input = ModelInput {
            node_num: n,
            valid: kept.len(),
            bbox: vec![0.0; BBOX_CHANNELS * n],
            centroid: vec![0.0; CENTROID_CHANNELS * n],
            one_hot: vec![0.0; config.num_classes * n],
            descriptor: None,
        };
        let descriptor_len = kept
            .first()
            .and_then(|&i| graph.nodes[i].descriptor.as_ref())
            .map(Vec::len);
        let mut descriptor = descriptor_len.map(|d| vec![0.0; d * n]);
        for (col, &i) in kept.iter().enumerate() {
            let node = &graph.nodes[i];
            for (row, v) in node.bbox_channels().into_iter().enumerate() {
                input.bbox[row * n + col] = v;
            }
            for row in 0..CENTROID_CHANNELS {
                input.centroid[row * n + col] = node.centroid[row];
            }
            if usize::from(node.class) < config.num_classes {
                input.one_hot[usize::from(node.class) * n + col] = 1.0;
            }
            match (&mut descriptor, &node.descriptor) {
                (Some(rows), Some(d)) if d.len() * n == rows.len() => {
                    for (row, v) in d.iter().enumerate() {
                        rows[row * n + col] = *v;
                    }
                }
                _ => descriptor = None,
            }
        }
        input.descriptor = descriptor;
        input
    }
}

/// Indices of the nodes to keep, ascending: all when they fit, else `n` drawn with `seed`.
fn sample_nodes(len: usize, n: usize, seed: u64) -> Vec<usize> {
    if len <= n {
        return (0..len).collect();
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut kept = sample(&mut rng, len, n).into_vec();
    kept.sort_unstable();
    kept
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::graph::Node;
    use crate::math::Point3;

    fn graph(n: usize) -> SemanticGraph {
        let nodes = (0..n)
            .map(|i| Node {
                class: (i % 12) as u8,
                centroid: Point3::new(i as f32, 0.5, -1.0),
                bbox: Node::bbox_from_channels([
                    i as f32 - 1.0,
                    i as f32 + 1.0,
                    0.0,
                    1.0,
                    -2.0,
                    0.0,
                ]),
                point_count: 10,
                descriptor: None,
            })
            .collect();
        SemanticGraph {
            nodes,
            ..Default::default()
        }
    }

    #[test]
    fn small_graphs_are_zero_padded_in_channel_rows() {
        let config = InputConfig {
            node_num: 5,
            num_classes: 12,
        };
        let input = ModelInput::from_graph(&graph(3), &config, 1);
        assert_eq!(input.valid, 3);
        assert_eq!(&input.bbox[0..5], &[-1.0, 0.0, 1.0, 0.0, 0.0]); // x_lo row
        assert_eq!(&input.bbox[5..10], &[1.0, 2.0, 3.0, 0.0, 0.0]); // x_hi row
        assert_eq!(&input.centroid[0..5], &[0.0, 1.0, 2.0, 0.0, 0.0]);
        assert_eq!(input.one_hot[0], 1.0); // node 0 is class 0
        assert_eq!(input.one_hot[5 + 1], 1.0); // node 1 is class 1
        assert_eq!(input.one_hot.iter().sum::<f32>(), 3.0);
    }

    #[test]
    fn large_graphs_are_sampled_in_order_and_reproducibly() {
        let config = InputConfig {
            node_num: 10,
            num_classes: 12,
        };
        let a = ModelInput::from_graph(&graph(40), &config, 7);
        let b = ModelInput::from_graph(&graph(40), &config, 7);
        let c = ModelInput::from_graph(&graph(40), &config, 8);
        assert_eq!(a, b);
        assert_ne!(a, c);
        let xs = &a.centroid[0..10];
        assert!(
            xs.windows(2).all(|w| w[0] < w[1]),
            "original order kept: {xs:?}"
        );
    }
}
