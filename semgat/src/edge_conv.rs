//! The EdgeConv layer of DGCNN (SGPR's graph convolution), without its normalisation.

use crate::edge_order::EdgeOrder;
use crate::gather::gather;
use crate::kernels::knn::Neighbours;
use burn::module::Param;
use burn::nn::Initializer;
use burn::prelude::*;

/// Configuration of an [`EdgeConv`].
#[derive(Config, Debug)]
pub struct EdgeConvConfig {
    /// Input features per node (F).
    pub d_input: usize,
    /// Output features per node (F').
    pub d_output: usize,
}

impl EdgeConvConfig {
    /// Initialises the layer (Kaiming-uniform, as torch's conv default).
    pub fn init<B: Backend>(&self, device: &B::Device) -> EdgeConv<B> {
        let fan_in = 2 * self.d_input;
        EdgeConv {
            weight: Initializer::KaimingUniform {
                gain: 1.0 / 3f64.sqrt(),
                fan_out_only: false,
            }
            .init_with([self.d_output, fan_in, 1, 1], Some(fan_in), None, device),
        }
    }
}

/// A 1x1 convolution without bias on every edge feature (`[h_j - h_i || h_i]` in SGPR).
///
/// Computed as one projection per node and a gather (see [`EdgeOrder`]).
#[derive(Module, Debug)]
pub struct EdgeConv<B: Backend> {
    /// `[F', 2F, 1, 1]`: the convolution weight in torch's layout.
    pub weight: Param<Tensor<B, 4>>,
}

impl<B: Backend> EdgeConv<B> {
    /// Transforms every edge of every node.
    ///
    /// # Shapes
    /// - h: `[rows, F]`
    /// - output: `[rows * k, F']` (row `r * k + m` is the m-th edge of node r)
    pub(crate) fn forward(
        &self,
        h: Tensor<B, 2>,
        neighbours: &Neighbours,
        order: EdgeOrder,
    ) -> Tensor<B, 2> {
        let [rows, d_in] = h.dims();
        let [d_out, d_edge, _, _] = self.weight.dims();
        let k = neighbours.k;
        let w = self.weight.val().reshape([d_out, d_edge]).transpose(); // [2F, F']
        let (w_centre, w_neighbour) = order.split(w, d_in);
        let p = h.clone().matmul(w_centre); // [rows, F']
        let q = h.matmul(w_neighbour); // [rows, F']
        let edges = p.unsqueeze_dim::<3>(1) + gather(neighbours, q); // [rows, k, F']
        edges.reshape([rows * k, d_out]) // [rows * k, F']
    }
}
