//! Multi-head self-attention with torch's packed input projection.

use crate::dropout::Mask;
use burn::module::Param;
use burn::nn::{Initializer, Linear, LinearConfig};
use burn::prelude::*;
use burn::tensor::activation::softmax;

/// Configuration of a [`SelfAttention`].
#[derive(Config, Debug)]
pub struct SelfAttentionConfig {
    /// Model width (E).
    pub d_model: usize,
    /// Heads; `d_model` must be a multiple.
    #[config(default = 8)]
    pub heads: usize,
}

impl SelfAttentionConfig {
    /// Initialises the layer as torch's `nn.MultiheadAttention` does.
    pub fn init<B: Backend>(&self, device: &B::Device) -> SelfAttention<B> {
        let e = self.d_model;
        SelfAttention {
            in_proj_weight: Initializer::XavierUniform { gain: 1.0 }.init_with(
                [3 * e, e],
                Some(e),
                Some(3 * e),
                device,
            ),
            in_proj_bias: Initializer::Zeros.init([3 * e], device),
            out_proj: LinearConfig::new(e, e).init(device),
            heads: self.heads,
        }
    }
}

/// `torch.nn.MultiheadAttention(E, heads)` applied as self-attention (query = key = value);
/// dropout on the attention weights in training, as torch's `dropout` argument. The packed `[3E, E]` input projection is kept as torch stores it.
#[derive(Module, Debug)]
pub struct SelfAttention<B: Backend> {
    /// `[3E, E]`: the query, key and value projections stacked (torch layout, rows out).
    pub in_proj_weight: Param<Tensor<B, 2>>,
    /// `[3E]`: their biases.
    pub in_proj_bias: Param<Tensor<B, 1>>,
    /// The output projection.
    pub out_proj: Linear<B>,
    /// Number of heads.
    pub heads: usize,
}

impl<B: Backend> SelfAttention<B> {
    /// Attends every node of a graph to all nodes of the same graph, as burn tensor ops (the
    /// reference; the encoder runs its attentions on the fused kernels, see
    /// [`crate::Kernels`]).
    ///
    /// # Shapes
    /// - x: `[batch, nodes, E]`
    /// - output: `[batch, nodes, E]`
    pub fn forward(&self, x: Tensor<B, 3>) -> Tensor<B, 3> {
        self.forward_reference(x, None)
    }

    /// Self-attention as burn tensor ops, with `mask` (element `((b h_count + h) n + i) n + j`
    /// for query i and key j) applied to the attention weights.
    ///
    /// # Shapes
    /// - x: `[batch, nodes, E]`
    /// - output: `[batch, nodes, E]`
    pub(crate) fn forward_reference(&self, x: Tensor<B, 3>, mask: Option<Mask>) -> Tensor<B, 3> {
        let [batch, nodes, e] = x.dims();
        let h = self.heads;
        let dh = e / h;
        let qkv = x
            .reshape([batch * nodes, e])
            .matmul(self.in_proj_weight.val().transpose())
            + self.in_proj_bias.val().unsqueeze_dim(0); // [batch * nodes, 3E]
        let qkv = qkv
            .reshape([batch, nodes, 3, h, dh])
            .permute([2, 0, 3, 1, 4]); // [3, batch, h, nodes, dh]
        let part = |i: usize| {
            qkv.clone().narrow(0, i, 1).reshape([batch, h, nodes, dh]) // [batch, h, nodes, dh]
        };
        let (q, k, v) = (part(0), part(1), part(2));
        let scores = q
            .mul_scalar(1.0 / (dh as f64).sqrt())
            .matmul(k.swap_dims(2, 3)); // [batch, h, nodes, nodes]
        let mut weights = softmax(scores, 3); // [batch, h, nodes, nodes]
        if let Some(mask) = mask {
            let dtype = weights.dtype();
            weights = weights
                * mask
                    .tensor::<B, 4>([batch, h, nodes, nodes], &v.device())
                    .cast(dtype);
        }
        let context = weights.matmul(v); // [batch, h, nodes, dh]
        let context = context.swap_dims(1, 2).reshape([batch * nodes, e]); // [batch * nodes, E]
        self.out_proj.forward(context).reshape([batch, nodes, e]) // [batch, nodes, E]
    }
}
