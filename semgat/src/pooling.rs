//! Graph embedding: node features to one graph vector.

use crate::attention::{SelfAttention, SelfAttentionConfig};
use crate::dropout::{Dropout, Site};
use burn::module::Param;
use burn::nn::Initializer;
use burn::prelude::*;
use burn::tensor::activation::sigmoid;
use serde::{Deserialize, Serialize};

/// How node features are pooled into the graph vector (ablation "ATT").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum PoolingKind {
    /// Self-attention over the nodes gives the context (the paper).
    SelfAttention,
    /// SimGNN's attention: the context is `tanh(mean_i f_i W)` (SGPR).
    SimGnn,
}

/// Configuration of a [`Pooling`].
#[derive(Config, Debug)]
pub struct PoolingConfig {
    /// Features per node (the graph vector's size).
    pub d_model: usize,
    /// The kind of pooling.
    #[config(default = "PoolingKind::SelfAttention")]
    pub kind: PoolingKind,
    /// Heads of the self-attention.
    #[config(default = 8)]
    pub heads: usize,
}

impl PoolingConfig {
    /// Initialises the pooling.
    pub fn init<B: Backend>(&self, device: &B::Device) -> Pooling<B> {
        Pooling {
            attention: (self.kind == PoolingKind::SelfAttention).then(|| {
                SelfAttentionConfig::new(self.d_model)
                    .with_heads(self.heads)
                    .init(device)
            }),
            weight_matrix: (self.kind == PoolingKind::SimGnn).then(|| {
                Initializer::XavierUniform { gain: 1.0 }.init_with(
                    [self.d_model, self.d_model],
                    Some(self.d_model),
                    Some(self.d_model),
                    device,
                )
            }),
        }
    }
}

/// Attention pooling: context `c = tanh(mean_i g_i)`, node weights `sigmoid(f_i . c)`,
/// graph vector `e = sum_i w_i f_i`, where `g` is the self-attention output or `f W`.
#[derive(Module, Debug)]
pub struct Pooling<B: Backend> {
    /// The self-attention over the nodes (paper).
    pub attention: Option<SelfAttention<B>>,
    /// `[d, d]`: SimGNN's context transform (SGPR).
    pub weight_matrix: Option<Param<Tensor<B, 2>>>,
}

impl<B: Backend> Pooling<B> {
    /// Pools every graph of a batch, as burn tensor ops (the reference; the encoder pools on
    /// the fused kernels, see [`crate::Kernels`]).
    ///
    /// # Shapes
    /// - f: `[batch, nodes, d]`
    /// - output: `[batch, d]`
    pub fn forward(&self, f: Tensor<B, 3>) -> Tensor<B, 2> {
        self.forward_reference(f, None)
    }

    /// Pools as burn tensor ops, with dropout on the self-attention's weights.
    ///
    /// # Shapes
    /// - f: `[batch, nodes, d]`
    /// - output: `[batch, d]`
    pub(crate) fn forward_reference(
        &self,
        f: Tensor<B, 3>,
        dropout: Option<Dropout>,
    ) -> Tensor<B, 2> {
        let [batch, nodes, d] = f.dims();
        let g = match (&self.attention, &self.weight_matrix) {
            (Some(attention), _) => attention
                .forward_reference(f.clone(), dropout.map(|d| d.mask(Site::PoolingAttention))),
            (None, Some(w)) => f
                .clone()
                .reshape([batch * nodes, d])
                .matmul(w.val())
                .reshape([batch, nodes, d]),
            (None, None) => f.clone(),
        }; // [batch, nodes, d]
        let context = g.mean_dim(1).tanh(); // [batch, 1, d]
        let weights = sigmoid(f.clone().matmul(context.swap_dims(1, 2))); // [batch, nodes, 1]
        (f * weights).sum_dim(1).reshape([batch, d]) // [batch, d]
    }
}
