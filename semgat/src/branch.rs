//! One branch of the encoder: a stack of graph layers on one kind of node input.

use crate::edge_conv::{EdgeConv, EdgeConvConfig};
use crate::gat::{GatConv, GatConvConfig, SLOPE};
use crate::host::from_host;
use crate::knn::{gram, knn_from_gram};
use crate::norm::batch_norm_rows;
use burn::nn::{BatchNorm, BatchNormConfig};
use burn::prelude::*;
use burn::tensor::activation::leaky_relu;
use serde::{Deserialize, Serialize};

/// The graph convolution of the branches (ablation "GAT vs EdgeConv").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Conv {
    /// Multi-head graph attention (the paper).
    Gat,
    /// DGCNN's EdgeConv with max aggregation (SGPR).
    EdgeConv,
}

/// The order of the two halves of the edge feature of node i and neighbour j.
///
/// With `W = [W_top; W_bot]`, `[h_i || h_j - h_i] W = h_i (W_top - W_bot) + h_j W_bot` and
/// `[h_j - h_i || h_i] W = h_i (W_bot - W_top) + h_j W_top`: one projection per node each.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum EdgeOrder {
    /// `[h_i || h_j - h_i]` (the paper's released code).
    CentreFirst,
    /// `[h_j - h_i || h_i]` (DGCNN's `get_graph_feature`, as in SG_PR).
    DifferenceFirst,
}

impl EdgeOrder {
    /// Splits a `[2F, F']` edge transform into the per-node projections `(centre, neighbour)`
    /// with `e W = h_i centre + h_j neighbour`.
    pub(crate) fn split<B: Backend>(
        self,
        w: Tensor<B, 2>,
        d_in: usize,
    ) -> (Tensor<B, 2>, Tensor<B, 2>) {
        let top = w.clone().narrow(0, 0, d_in);
        let bottom = w.narrow(0, d_in, d_in);
        match self {
            EdgeOrder::CentreFirst => (top - bottom.clone(), bottom),
            EdgeOrder::DifferenceFirst => (bottom - top.clone(), top),
        }
    }
}

/// Configuration of a [`Branch`].
#[derive(Config, Debug)]
pub struct BranchConfig {
    /// Input features per node.
    pub d_input: usize,
    /// Output features of each layer, in order.
    pub layers: Vec<usize>,
    /// The graph convolution.
    #[config(default = "Conv::Gat")]
    pub conv: Conv,
    /// Neighbours per node, the node itself included.
    #[config(default = 10)]
    pub k: usize,
    /// The order of the edge feature's halves.
    #[config(default = "EdgeOrder::CentreFirst")]
    pub edge_order: EdgeOrder,
    /// Channels per attention head (GAT only).
    #[config(default = 4)]
    pub head_channels: usize,
}

impl BranchConfig {
    /// Initialises the branch.
    pub fn init<B: Backend>(&self, device: &B::Device) -> Branch<B> {
        let mut d_in = self.d_input;
        let layers = self
            .layers
            .iter()
            .map(|&d_out| {
                let layer = GraphLayer {
                    gat: (self.conv == Conv::Gat).then(|| {
                        GatConvConfig::new(d_in, d_out)
                            .with_head_channels(self.head_channels)
                            .init(device)
                    }),
                    edge: (self.conv == Conv::EdgeConv)
                        .then(|| EdgeConvConfig::new(d_in, d_out).init(device)),
                    norm: BatchNormConfig::new(d_out).init(device),
                };
                d_in = d_out;
                layer
            })
            .collect();
        Branch {
            layers,
            k: self.k,
            edge_order: self.edge_order,
        }
    }
}

/// One graph layer: kNN on its input, convolution, BatchNorm, LeakyReLU 0.2.
#[derive(Module, Debug)]
pub struct GraphLayer<B: Backend> {
    /// The attention convolution, when the branch uses GAT.
    pub gat: Option<GatConv<B>>,
    /// The edge convolution, when the branch uses EdgeConv.
    pub edge: Option<EdgeConv<B>>,
    /// The normalisation after the convolution.
    pub norm: BatchNorm<B>,
}

/// A stack of graph layers; the kNN graph is recomputed before every layer on its input.
#[derive(Module, Debug)]
pub struct Branch<B: Backend> {
    /// The layers, first to last.
    pub layers: Vec<GraphLayer<B>>,
    /// Neighbours per node, the node itself included.
    pub k: usize,
    /// The order of the edge feature's halves.
    pub edge_order: EdgeOrder,
}

impl<B: Backend> Branch<B> {
    /// Runs the branch on a batch of graphs (fused kernels in inference, see [`Kernels`]).
    ///
    /// # Shapes
    /// - x: `[batch, nodes, d_input]`
    /// - output: `[batch, nodes, last layer's outputs]`
    pub fn forward(&self, x: Tensor<B, 3>) -> Tensor<B, 3> {
        let kernels = Kernels::auto::<B>(&x.device());
        self.forward_with(x, kernels)
    }

    /// Runs the branch with the chosen kernels.
    ///
    /// # Shapes
    /// - x: `[batch, nodes, d_input]`
    /// - output: `[batch, nodes, last layer's outputs]`
    pub fn forward_with(&self, x: Tensor<B, 3>, kernels: Kernels) -> Tensor<B, 3> {
        let [batch, nodes, d_input] = x.dims();
        let rows = batch * nodes;
        let device = x.device();
        let mut h = x.reshape([rows, d_input]); // [rows, F]
        for layer in &self.layers {
            let neighbours = knn_from_gram(&gram(h.clone(), batch, nodes), batch, nodes, self.k);
            h = match (kernels, &layer.gat, &layer.edge) {
                (Kernels::Fused, Some(gat), _) => {
                    let out = gat.forward_fused(h, &neighbours, self.edge_order, &layer.norm);
                    let d_out = gat.a.dims().iter().product();
                    from_host(out, rows, d_out, &device) // [rows, F']
                }
                (Kernels::Fused, None, Some(edge)) => {
                    let out = edge.forward_fused(h, &neighbours, self.edge_order, &layer.norm);
                    from_host(out, rows, edge.weight.dims()[0], &device) // [rows, F']
                }
                _ => self.layer_tensor_ops(layer, h, &neighbours, rows),
            };
        }
        let d_out = h.dims()[1];
        h.reshape([batch, nodes, d_out]) // [batch, nodes, F']
    }

    /// One layer as burn tensor ops (differentiable).
    fn layer_tensor_ops(
        &self,
        layer: &GraphLayer<B>,
        h: Tensor<B, 2>,
        neighbours: &crate::knn::Neighbours,
        rows: usize,
    ) -> Tensor<B, 2> {
        match (&layer.gat, &layer.edge) {
            (Some(gat), _) => {
                let y = gat.forward(h, neighbours, self.edge_order); // [rows, F']
                leaky_relu(batch_norm_rows(&layer.norm, y), SLOPE)
            }
            (None, Some(edge)) => {
                let y = edge.forward(h, neighbours, self.edge_order); // [rows * k, F']
                let d_out = y.dims()[1];
                leaky_relu(batch_norm_rows(&layer.norm, y), SLOPE)
                    .reshape([rows, neighbours.k, d_out])
                    .max_dim(1)
                    .reshape([rows, d_out]) // [rows, F']
            }
            (None, None) => h,
        }
    }
}

/// Which implementation runs the graph layers and attentions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kernels {
    /// Projections as burn matmuls, per-edge and attention work in fused host loops
    /// (inference only: not differentiable).
    Fused,
    /// Everything as burn tensor ops (differentiable; used for training).
    TensorOps,
}

impl Kernels {
    /// [`Kernels::TensorOps`] when the backend records gradients, else [`Kernels::Fused`].
    pub fn auto<B: Backend>(device: &B::Device) -> Self {
        if B::ad_enabled(device) {
            Kernels::TensorOps
        } else {
            Kernels::Fused
        }
    }
}
