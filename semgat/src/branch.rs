//! One branch of the encoder: a stack of graph layers on one kind of node input.

use crate::Result;
use crate::dropout::{Dropout, Site};
use crate::edge_conv::{EdgeConv, EdgeConvConfig};
use crate::edge_order::EdgeOrder;
use crate::gat::{GatConv, GatConvConfig, SLOPE};
use crate::host::to_host;
use crate::kernels::knn::Neighbours;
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
    /// Runs the branch on a batch of graphs as burn tensor ops (the reference; the encoder
    /// runs its branches on the fused kernels, see [`Kernels`]).
    ///
    /// # Shapes
    /// - x: `[batch, nodes, d_input]`
    /// - output: `[batch, nodes, last layer's outputs]`
    ///
    /// # Panics
    /// When the backend cannot read the layer inputs back for the kNN selection.
    pub fn forward(&self, x: Tensor<B, 3>) -> Tensor<B, 3> {
        self.forward_reference(x, None, 0)
            .unwrap_or_else(|e| panic!("branch forward: {e}"))
    }

    /// The branch as burn tensor ops, with dropout after every layer (masks of branch
    /// `site`).
    pub(crate) fn forward_reference(
        &self,
        x: Tensor<B, 3>,
        dropout: Option<Dropout>,
        site: usize,
    ) -> Result<Tensor<B, 3>> {
        let [batch, nodes, d_input] = x.dims();
        let rows = batch * nodes;
        let mut h = x.reshape([rows, d_input]); // [rows, F]
        for (l, layer) in self.layers.iter().enumerate() {
            let dims = h.dims()[1];
            let neighbours = Neighbours::of(&to_host(h.clone())?, batch, nodes, dims, self.k);
            h = self.layer_tensor_ops(layer, h, &neighbours, rows);
            if let Some(d) = dropout {
                let mask = d.mask(Site::Layer {
                    branch: site,
                    layer: l,
                });
                let (shape, device) = (h.dims(), h.device());
                h = h.clone() * mask.tensor::<B, 2>(shape, &device).cast(h.dtype());
            }
        }
        let d_out = h.dims()[1];
        Ok(h.reshape([batch, nodes, d_out])) // [batch, nodes, F']
    }

    /// One layer as burn tensor ops (differentiable).
    fn layer_tensor_ops(
        &self,
        layer: &GraphLayer<B>,
        h: Tensor<B, 2>,
        neighbours: &Neighbours,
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

/// Which implementation runs the encoder.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kernels {
    /// The whole encoder on fused host kernels, forward and backward (one custom autodiff
    /// operation under `Autodiff<X>`; inference on any backend). Falls back to
    /// [`Kernels::TensorOps`] where it does not apply.
    Fused,
    /// Everything as burn tensor ops (the reference implementation).
    TensorOps,
}

impl Kernels {
    /// [`Kernels::Fused`] where it applies: inference on any backend, training on the
    /// backends that record it (`Autodiff` over any [`crate::FusedBackend`]); else
    /// [`Kernels::TensorOps`].
    pub fn auto<B: crate::FusedBackend>(device: &B::Device) -> Self {
        if !B::ad_enabled(device) || B::fused_recorder().is_some() {
            Kernels::Fused
        } else {
            Kernels::TensorOps
        }
    }
}
