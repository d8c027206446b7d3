//! The comparison head: two graph vectors to a similarity score.

use burn::module::Param;
use burn::nn::{Initializer, Linear, LinearConfig};
use burn::prelude::*;
use burn::tensor::activation::{relu, sigmoid};

/// Configuration of a [`Comparator`].
#[derive(Config, Debug)]
pub struct ComparatorConfig {
    /// Size of the graph vectors.
    #[config(default = 32)]
    pub vector_size: usize,
    /// Slices of the tensor network.
    #[config(default = 16)]
    pub tensor_neurons: usize,
    /// Width of the hidden fully connected layer.
    #[config(default = 16)]
    pub bottleneck: usize,
    /// The paper's DIFF term: the tensor term on `d = e1 - e2` plus `W_diff |d|` (ablation
    /// "DIFF"); without it, SGPR's tensor network `e1^T W e2`.
    #[config(default = true)]
    pub diff: bool,
}

impl ComparatorConfig {
    /// The paper's comparator (with DIFF).
    pub fn paper() -> Self {
        Self::new()
    }

    /// SGPR's comparator (tensor network without DIFF).
    pub fn sgpr() -> Self {
        Self::new().with_diff(false)
    }

    /// Initialises the comparator.
    pub fn init<B: Backend>(&self, device: &B::Device) -> Comparator<B> {
        let (v, s) = (self.vector_size, self.tensor_neurons);
        let xavier = Initializer::XavierUniform { gain: 1.0 };
        Comparator {
            weight_matrix: xavier.init_with([v, v, s], Some(v), Some(v), device),
            weight_matrix_block: xavier.init_with([s, 2 * v], Some(2 * v), Some(s), device),
            bias: xavier.init_with([s, 1], Some(1), Some(s), device),
            difference_matrix: self
                .diff
                .then(|| xavier.init_with([s, v], Some(v), Some(s), device)),
            fully_connected_first: LinearConfig::new(s, self.bottleneck).init(device),
            scoring_layer: LinearConfig::new(self.bottleneck, 1).init(device),
        }
    }
}

/// Tensor network (with the optional DIFF term), then Linear + ReLU, Linear, sigmoid.
#[derive(Module, Debug)]
pub struct Comparator<B: Backend> {
    /// `[V, V, S]`: the bilinear slices `W[:, :, s]`.
    pub weight_matrix: Param<Tensor<B, 3>>,
    /// `[S, 2V]`: the linear term on `[e1; e2]`.
    pub weight_matrix_block: Param<Tensor<B, 2>>,
    /// `[S, 1]`: the bias of the tensor network.
    pub bias: Param<Tensor<B, 2>>,
    /// `[S, V]`: the DIFF term on `|e1 - e2|`, when configured.
    pub difference_matrix: Option<Param<Tensor<B, 2>>>,
    /// The hidden layer.
    pub fully_connected_first: Linear<B>,
    /// The output layer.
    pub scoring_layer: Linear<B>,
}

/// Graph vectors with the comparator's per-vector terms computed once, for comparing many
/// pairs at the cost of the pair terms only.
#[derive(Clone, Debug)]
pub struct PreparedVectors<B: Backend> {
    /// `[M, V]`: the graph vectors.
    pub vectors: Tensor<B, 2>,
    /// `[M, S]`: the vector's own terms when it is the first of a pair (bias included).
    pub first: Tensor<B, 2>,
    /// `[M, S]`: the vector's own terms when it is the second of a pair.
    pub second: Tensor<B, 2>,
}

impl<B: Backend> Comparator<B> {
    /// `x1^T W[:, :, s] x2` for every row and slice.
    ///
    /// # Shapes
    /// - x1, x2: `[batch, V]`
    /// - output: `[batch, S]`
    fn bilinear(&self, x1: Tensor<B, 2>, x2: Tensor<B, 2>) -> Tensor<B, 2> {
        let [v, _, s] = self.weight_matrix.dims();
        let batch = x1.dims()[0];
        x1.matmul(self.weight_matrix.val().reshape([v, v * s]))
            .reshape([batch, v, s]) // [batch, V, S]
            .mul(x2.unsqueeze_dim(2))
            .sum_dim(1)
            .reshape([batch, s]) // [batch, S]
    }

    /// The head after the tensor network: ReLU, Linear + ReLU, Linear, sigmoid.
    ///
    /// # Shapes
    /// - z: `[batch, S]`
    /// - output: `[batch]`
    fn head(&self, z: Tensor<B, 2>) -> Tensor<B, 1> {
        let batch = z.dims()[0];
        let h = relu(self.fully_connected_first.forward(relu(z)));
        sigmoid(self.scoring_layer.forward(h)).reshape([batch])
    }

    /// Scores pairs of graph vectors, row by row, exactly as the released code.
    ///
    /// # Shapes
    /// - e1, e2: `[batch, V]`
    /// - output: `[batch]`, in (0, 1)
    pub fn forward(&self, e1: Tensor<B, 2>, e2: Tensor<B, 2>) -> Tensor<B, 1> {
        let s = self.weight_matrix.dims()[2];
        let block = Tensor::cat(vec![e1.clone(), e2.clone()], 1)
            .matmul(self.weight_matrix_block.val().transpose()); // [batch, S]
        let bias = self.bias.val().reshape([1, s]);
        let z = match &self.difference_matrix {
            Some(wd) => {
                let d = e1 - e2; // [batch, V]
                self.bilinear(d.clone(), d.clone()) + d.abs().matmul(wd.val().transpose())
            }
            None => self.bilinear(e1, e2),
        } + block
            + bias; // [batch, S]
        self.head(z)
    }

    /// Computes the per-vector terms of `vectors` once (see [`Comparator::score_matrix`]).
    ///
    /// # Shapes
    /// - vectors: `[M, V]`
    pub fn prepare(&self, vectors: Tensor<B, 2>) -> PreparedVectors<B> {
        let [v, _, s] = self.weight_matrix.dims();
        let m = vectors.dims()[0];
        if m == 0 {
            // burn's matmul does not take empty operands.
            let device = vectors.device();
            return PreparedVectors {
                vectors,
                first: Tensor::zeros([0, s], &device),
                second: Tensor::zeros([0, s], &device),
            };
        }
        let block = self.weight_matrix_block.val(); // [S, 2V]
        let w1 = block.clone().slice([0..s, 0..v]).transpose(); // [V, S]
        let w2 = block.slice([0..s, v..2 * v]).transpose(); // [V, S]
        let mut first = vectors.clone().matmul(w1) + self.bias.val().reshape([1, s]);
        let mut second = vectors.clone().matmul(w2);
        if self.difference_matrix.is_some() {
            // (e1 - e2)^T W (e1 - e2) = e1^T W e1 + e2^T W e2 - e1^T (W + W^T) e2.
            let own = self.bilinear(vectors.clone(), vectors.clone());
            first = first + own.clone();
            second = second + own;
        }
        PreparedVectors {
            vectors,
            first,
            second,
        }
    }

    /// Scores every vector of `a` (first of the pair) against every vector of `b` (second),
    /// paying only the pair terms: one `[V] x [V, S]` product and, with DIFF, `|a - b|`.
    ///
    /// Agrees with [`Comparator::forward`] up to float rounding (the DIFF quadratic form is
    /// expanded, so nearly equal vectors lose a few digits in the tensor term).
    ///
    /// # Shapes
    /// - output: `[Qa, Mb]`, in (0, 1)
    pub fn score_matrix(&self, a: &PreparedVectors<B>, b: &PreparedVectors<B>) -> Tensor<B, 2> {
        let [v, _, s] = self.weight_matrix.dims();
        let qa = a.vectors.dims()[0];
        let mb = b.vectors.dims()[0];
        let w = self.weight_matrix.val(); // [V(i), V(j), S]
        let cross_w = match self.difference_matrix {
            Some(_) => (w.clone() + w.swap_dims(0, 1)).neg(),
            None => w,
        };
        let u = a
            .vectors
            .clone()
            .matmul(cross_w.reshape([v, v * s])) // [Qa, V(j) * S]
            .reshape([qa, v, s])
            .swap_dims(1, 2)
            .reshape([qa * s, v]); // [Qa * S, V]
        let cross = u
            .matmul(b.vectors.clone().transpose()) // [Qa * S, Mb]
            .reshape([qa, s, mb])
            .swap_dims(1, 2); // [Qa, Mb, S]
        let mut z = cross + a.first.clone().unsqueeze_dim(1) + b.second.clone().unsqueeze_dim(0); // [Qa, Mb, S]
        if let Some(wd) = &self.difference_matrix {
            let d = (a.vectors.clone().unsqueeze_dim::<3>(1) - b.vectors.clone().unsqueeze_dim(0))
                .abs()
                .reshape([qa * mb, v]); // [Qa * Mb, V]
            z = z + d.matmul(wd.val().transpose()).reshape([qa, mb, s]);
        }
        self.head(z.reshape([qa * mb, s])).reshape([qa, mb]) // [Qa, Mb]
    }
}
