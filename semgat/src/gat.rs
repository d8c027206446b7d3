//! The graph attention layer on kNN edges (the paper's graph convolution).

use crate::edge_order::EdgeOrder;
use crate::gather::gather;
pub(crate) use crate::kernels::activation::SLOPE;
use crate::kernels::knn::Neighbours;
use burn::module::Param;
use burn::nn::Initializer;
use burn::prelude::*;
use burn::tensor::activation::{leaky_relu, softmax};

/// Configuration of a [`GatConv`].
#[derive(Config, Debug)]
pub struct GatConvConfig {
    /// Input features per node (F).
    pub d_input: usize,
    /// Output features per node (F'), heads of `head_channels` concatenated.
    pub d_output: usize,
    /// Channels per head.
    #[config(default = 4)]
    pub head_channels: usize,
}

impl GatConvConfig {
    /// Initialises the layer (Xavier-uniform weights and attention vectors).
    pub fn init<B: Backend>(&self, device: &B::Device) -> GatConv<B> {
        let heads = self.d_output / self.head_channels.max(1);
        let init = Initializer::XavierUniform { gain: 1.0 };
        GatConv {
            weights: init.init_with(
                [2 * self.d_input, self.d_output],
                Some(2 * self.d_input),
                Some(self.d_output),
                device,
            ),
            a: init.init_with(
                [self.head_channels, heads],
                Some(self.head_channels),
                Some(1),
                device,
            ),
        }
    }
}

/// Multi-head graph attention over each node's k nearest neighbours.
///
/// For edge feature `e = [h_i || h_j - h_i]` and head `z`: `hw = e W_z`, score
/// `LeakyReLU(hw a_z)`, softmax over the k neighbours, output `LeakyReLU(sum_j alpha_j hw_j)`.
/// Since `e W = h_i (W_top - W_bot) + h_j W_bot`, the layer projects every node once and
/// gathers the neighbours' projections, instead of transforming k edge features per node
/// (see [`EdgeOrder`] for the other order).
#[derive(Module, Debug)]
pub struct GatConv<B: Backend> {
    /// `[2F, F']`: the edge transform (columns `4z..4z+3` belong to head z).
    pub weights: Param<Tensor<B, 2>>,
    /// `[head_channels, heads]`: the attention vector of each head (column z).
    pub a: Param<Tensor<B, 2>>,
}

impl<B: Backend> GatConv<B> {
    /// Applies the layer to every node.
    ///
    /// # Shapes
    /// - h: `[rows, F]` (rows = batch * nodes)
    /// - neighbours: `k` per row
    /// - output: `[rows, F']`
    pub(crate) fn forward(
        &self,
        h: Tensor<B, 2>,
        neighbours: &Neighbours,
        order: EdgeOrder,
    ) -> Tensor<B, 2> {
        let [rows, d_in] = h.dims();
        let [head_channels, heads] = self.a.dims();
        let d_out = heads * head_channels;
        let k = neighbours.k;
        let device = h.device();
        let (w_centre, w_neighbour) = order.split(self.weights.val(), d_in);
        let p = h.clone().matmul(w_centre); // [rows, F']
        let q = h.matmul(w_neighbour); // [rows, F']
        // Block-diagonal [F', heads]: column z holds a_z in rows 4z..4z+3.
        let a = self.a.val().transpose().reshape([d_out, 1])
            * head_mask::<B>(heads, head_channels, &device).cast(p.dtype());
        let score_p = p.clone().matmul(a.clone()); // [rows, heads]
        let score_q = q.clone().matmul(a); // [rows, heads]
        let score = score_p.unsqueeze_dim::<3>(1) + gather(neighbours, score_q); // [rows, k, heads]
        let alpha = softmax(leaky_relu(score, SLOPE), 1); // [rows, k, heads]
        let q_nb = gather(neighbours, q).reshape([rows, k, heads, head_channels]);
        let mixed = (q_nb * alpha.unsqueeze_dim::<4>(3))
            .sum_dim(1)
            .reshape([rows, d_out]); // [rows, F']
        // The softmax weights sum to one, so the centre term passes through unchanged.
        leaky_relu(p + mixed, SLOPE)
    }
}

/// `[heads * c, heads]` with ones where row `r` belongs to head `r / c`.
fn head_mask<B: Backend>(heads: usize, c: usize, device: &B::Device) -> Tensor<B, 2> {
    let mut m = vec![0f32; heads * c * heads];
    for r in 0..heads * c {
        m[r * heads + r / c] = 1.0;
    }
    Tensor::from_data(TensorData::new(m, [heads * c, heads]), device)
}
