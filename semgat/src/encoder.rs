//! The graph encoder: branches, fusion, graph embedding.

use crate::Result;
use crate::attention::{SelfAttention, SelfAttentionConfig};
use crate::branch::{Branch, BranchConfig, Conv, Kernels};
use crate::data::{Geometry, GraphBatch};
use crate::dropout::{Dropout, Site};
use crate::edge_order::EdgeOrder;
use crate::gat::SLOPE;
use crate::norm::batch_norm_rows;
use crate::pooling::{Pooling, PoolingConfig, PoolingKind};
use burn::module::Param;
use burn::nn::{BatchNorm, BatchNormConfig, Initializer};
use burn::prelude::*;
use burn::tensor::activation::leaky_relu;
use serde::{Deserialize, Serialize};

/// How the branch outputs become one node embedding.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Fusion {
    /// Concatenation, self-attention over the nodes, average pooling of the features with
    /// window = number of branches (the paper).
    SelfAttention,
    /// Concatenation, 1x1 convolution without bias, BatchNorm, LeakyReLU (SGPR).
    Conv,
}

/// The encoder's configuration: the ablation grid of the paper.
#[derive(Config, Debug)]
pub struct EncoderConfig {
    /// Graph convolution of the branches.
    #[config(default = "Conv::Gat")]
    pub conv: Conv,
    /// The geometry branch's descriptor, `None` for no geometry branch.
    #[config(default = "Some(Geometry::BBox)")]
    pub geometry: Option<Geometry>,
    /// Fusion of the branches.
    #[config(default = "Fusion::SelfAttention")]
    pub fusion: Fusion,
    /// Graph embedding.
    #[config(default = "PoolingKind::SelfAttention")]
    pub pooling: PoolingKind,
    /// Neighbours per node, the node itself included.
    #[config(default = 10)]
    pub k: usize,
    /// The order of the edge feature's halves.
    #[config(default = "EdgeOrder::CentreFirst")]
    pub edge_order: EdgeOrder,
    /// Node columns of the input (graphs are padded or sampled to this).
    #[config(default = 50)]
    pub node_num: usize,
    /// Number of node classes (one-hot width).
    #[config(default = 12)]
    pub num_classes: usize,
    /// Outputs of the hidden graph layers of each branch.
    #[config(default = "vec![64, 64]")]
    pub hidden: Vec<usize>,
    /// Size of the graph vector (and of the branches' last layer).
    #[config(default = 32)]
    pub vector_size: usize,
    /// Channels per GAT head.
    #[config(default = 4)]
    pub head_channels: usize,
    /// Heads of the self-attentions.
    #[config(default = 8)]
    pub attention_heads: usize,
    /// Dropout rate in training (0 = off): on every graph layer's output and on the
    /// attention weights of the fusion's and the pooling's self-attention (the released
    /// recipe uses 0.05). Drawn only when a forward pass is given a seed
    /// ([`Encoder::forward_dropout`]); never in inference.
    #[config(default = 0.0)]
    pub dropout: f64,
}

impl EncoderConfig {
    /// The paper's encoder (50 nodes, k = 10, GAT, bbox geometry, attention fusion and
    /// attention graph embedding, 32-d vectors).
    pub fn paper() -> Self {
        Self::new()
    }

    /// SGPR's encoder (100 nodes, EdgeConv on centroid and one-hot, conv fusion, SimGNN).
    pub fn sgpr() -> Self {
        Self::new()
            .with_conv(Conv::EdgeConv)
            .with_geometry(None)
            .with_fusion(Fusion::Conv)
            .with_pooling(PoolingKind::SimGnn)
            .with_edge_order(EdgeOrder::DifferenceFirst)
            .with_node_num(100)
    }

    /// The semgraph input layout this encoder reads.
    pub fn input_config(&self) -> semgraph::InputConfig {
        semgraph::InputConfig {
            node_num: self.node_num,
            num_classes: self.num_classes,
        }
    }

    /// Initialises the encoder.
    pub fn init<B: Backend>(&self, device: &B::Device) -> Encoder<B> {
        let mut layers = self.hidden.clone();
        layers.push(self.vector_size);
        let branch = |d_input: usize| {
            BranchConfig::new(d_input, layers.clone())
                .with_conv(self.conv)
                .with_k(self.k)
                .with_edge_order(self.edge_order)
                .with_head_channels(self.head_channels)
                .init(device)
        };
        let branches = 2 + usize::from(self.geometry.is_some());
        let fused = branches * self.vector_size;
        Encoder {
            geometry: self.geometry.map(|g| branch(g.channels())),
            centroid: branch(semgraph::CENTROID_CHANNELS),
            semantic: branch(self.num_classes),
            fusion_attention: (self.fusion == Fusion::SelfAttention).then(|| {
                SelfAttentionConfig::new(fused)
                    .with_heads(self.attention_heads)
                    .init(device)
            }),
            fusion_conv: (self.fusion == Fusion::Conv).then(|| FusionConv {
                weight: Initializer::KaimingUniform {
                    gain: 1.0 / 3f64.sqrt(),
                    fan_out_only: false,
                }
                .init_with([self.vector_size, fused, 1], Some(fused), None, device),
                norm: BatchNormConfig::new(self.vector_size).init(device),
            }),
            pooling: PoolingConfig::new(self.vector_size)
                .with_kind(self.pooling)
                .with_heads(self.attention_heads)
                .init(device),
            dropout: self.dropout,
        }
    }
}

/// SGPR's fusion: 1x1 convolution without bias, BatchNorm, LeakyReLU 0.2.
#[derive(Module, Debug)]
pub struct FusionConv<B: Backend> {
    /// `[out, in, 1]`: the convolution weight in torch's layout.
    pub weight: Param<Tensor<B, 3>>,
    /// The normalisation.
    pub norm: BatchNorm<B>,
}

/// Encodes a batch of graphs into graph vectors; shared by both graphs of a pair.
#[derive(Module, Debug)]
pub struct Encoder<B: Backend> {
    /// The geometry branch (bbox or FPFH), when configured.
    pub geometry: Option<Branch<B>>,
    /// The centroid branch.
    pub centroid: Branch<B>,
    /// The one-hot (semantic) branch.
    pub semantic: Branch<B>,
    /// Attention fusion (paper).
    pub fusion_attention: Option<SelfAttention<B>>,
    /// Convolution fusion (SGPR).
    pub fusion_conv: Option<FusionConv<B>>,
    /// The graph embedding.
    pub pooling: Pooling<B>,
    /// Dropout rate in training (see [`EncoderConfig::dropout`]).
    pub dropout: f64,
}

impl<B: crate::FusedBackend> Encoder<B> {
    /// Node embeddings of a batch of graphs as burn tensor ops (the reference).
    ///
    /// # Shapes
    /// - output: `[batch, nodes, vector_size]`
    fn nodes_reference(
        &self,
        input: &GraphBatch<B>,
        dropout: Option<Dropout>,
    ) -> Result<Tensor<B, 3>> {
        let mut parts = Vec::with_capacity(3);
        if let (Some(branch), Some(x)) = (&self.geometry, &input.geometry) {
            parts.push(branch.forward_reference(x.clone(), dropout, 0)?);
        }
        parts.push(
            self.centroid
                .forward_reference(input.centroid.clone(), dropout, 1)?,
        );
        parts.push(
            self.semantic
                .forward_reference(input.one_hot.clone(), dropout, 2)?,
        );
        let branches = parts.len();
        let x = Tensor::cat(parts, 2); // [batch, nodes, branches * d]
        let [batch, nodes, fused] = x.dims();
        if let Some(attention) = &self.fusion_attention {
            // Average pooling, window and stride = branches, over the features.
            let d = fused / branches;
            let mask = dropout.map(|d| d.mask(Site::FusionAttention));
            return Ok(attention
                .forward_reference(x, mask)
                .reshape([batch, nodes, d, branches])
                .mean_dim(3)
                .reshape([batch, nodes, d])); // [batch, nodes, d]
        }
        if let Some(conv) = &self.fusion_conv {
            let [d, _, _] = conv.weight.dims();
            let w = conv.weight.val().reshape([d, fused]).transpose(); // [fused, d]
            let y = x.reshape([batch * nodes, fused]).matmul(w); // [rows, d]
            return Ok(leaky_relu(batch_norm_rows(&conv.norm, y), SLOPE).reshape([batch, nodes, d]));
        }
        Ok(x)
    }

    /// Graph vectors of a batch of graphs ([`Kernels::auto`], no dropout).
    ///
    /// # Shapes
    /// - output: `[batch, vector_size]`
    ///
    /// # Panics
    /// When the backend cannot read a tensor back (see [`Encoder::try_forward`]).
    pub fn forward(&self, input: &GraphBatch<B>) -> Tensor<B, 2> {
        self.forward_with(input, Kernels::auto::<B>(&input.centroid.device()))
    }

    /// Graph vectors of a batch of graphs with the chosen kernels, no dropout.
    ///
    /// # Shapes
    /// - output: `[batch, vector_size]`
    ///
    /// # Panics
    /// When the backend cannot read a tensor back (see [`Encoder::try_forward`]).
    pub fn forward_with(&self, input: &GraphBatch<B>, kernels: Kernels) -> Tensor<B, 2> {
        self.try_forward(input, kernels, None)
            .unwrap_or_else(|e| panic!("encoder forward: {e}"))
    }

    /// Graph vectors of a batch in training, with dropout (rate [`Encoder::dropout`]) drawn
    /// from `seed` (see [`crate::training::step_seed`]), [`Kernels::auto`].
    ///
    /// # Shapes
    /// - output: `[batch, vector_size]`
    ///
    /// # Panics
    /// When the backend cannot read a tensor back (see [`Encoder::try_forward`]).
    pub fn forward_dropout(&self, input: &GraphBatch<B>, seed: u64) -> Tensor<B, 2> {
        let kernels = Kernels::auto::<B>(&input.centroid.device());
        self.try_forward(input, kernels, Some(seed))
            .unwrap_or_else(|e| panic!("encoder forward: {e}"))
    }

    /// Graph vectors of a batch with the chosen kernels; dropout when `dropout_seed` is
    /// given and [`Encoder::dropout`] is positive (both kernels draw the same masks).
    ///
    /// # Shapes
    /// - output: `[batch, vector_size]`
    ///
    /// # Errors
    /// [`crate::Error::TensorRead`] when the backend cannot read a tensor back,
    /// [`crate::Error::Input`] when the batch lacks an input the encoder reads or its widths
    /// differ from the branches'.
    pub fn try_forward(
        &self,
        input: &GraphBatch<B>,
        kernels: Kernels,
        dropout_seed: Option<u64>,
    ) -> Result<Tensor<B, 2>> {
        let dropout = Dropout::new(self.dropout, dropout_seed);
        if kernels == Kernels::Fused
            && let Some((plan, parts)) = self.kernel_plan()
            && let Some(vectors) = crate::fused::encode(plan, parts, input, dropout)
        {
            return vectors;
        }
        let nodes = self.nodes_reference(input, dropout)?;
        Ok(self.pooling.forward_reference(nodes, dropout))
    }
}
