//! The order of the two halves of an edge feature, and the per-node projections it implies.

use burn::prelude::*;
use serde::{Deserialize, Serialize};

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

    /// [`EdgeOrder::split`] on the host: `w` (`[2F, F']`, row-major) to `[centre | neighbour]`
    /// (`[F, 2F']`).
    pub(crate) fn split_host(self, w: &[f32], d_in: usize, d_out: usize) -> Vec<f32> {
        let mut out = vec![0f32; d_in * 2 * d_out];
        for (f, row) in out.chunks_exact_mut(2 * d_out).enumerate() {
            let top = &w[f * d_out..(f + 1) * d_out];
            let bottom = &w[(d_in + f) * d_out..(d_in + f + 1) * d_out];
            let (plus, minus) = match self {
                EdgeOrder::CentreFirst => (top, bottom),
                EdgeOrder::DifferenceFirst => (bottom, top),
            };
            for o in 0..d_out {
                row[o] = plus[o] - minus[o];
                row[d_out + o] = minus[o];
            }
        }
        out
    }

    /// The gradient at `w` from the gradient at [`EdgeOrder::split_host`]'s output.
    pub(crate) fn split_host_grad(self, g: &[f32], d_in: usize, d_out: usize) -> Vec<f32> {
        let mut out = vec![0f32; 2 * d_in * d_out];
        let (top, bottom) = out.split_at_mut(d_in * d_out);
        for (f, row) in g.chunks_exact(2 * d_out).enumerate() {
            let (plus, minus) = match self {
                EdgeOrder::CentreFirst => (&mut top[f * d_out..], &mut bottom[f * d_out..]),
                EdgeOrder::DifferenceFirst => (&mut bottom[f * d_out..], &mut top[f * d_out..]),
            };
            for o in 0..d_out {
                plus[o] = row[o];
                minus[o] = row[d_out + o] - row[o];
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn host_split_is_the_tensor_split_and_its_gradient_the_adjoint() {
        type B = burn_ndarray::NdArray<f32>;
        let device = Default::default();
        let (d_in, d_out) = (3, 2);
        let w: Vec<f32> = (0..2 * d_in * d_out)
            .map(|i| (i * i) as f32 * 0.1 - 1.0)
            .collect();
        let g: Vec<f32> = (0..2 * d_in * d_out).map(|i| (i as f32).sin()).collect();
        for order in [EdgeOrder::CentreFirst, EdgeOrder::DifferenceFirst] {
            let t =
                Tensor::<B, 2>::from_data(TensorData::new(w.clone(), [2 * d_in, d_out]), &device);
            let (c, n) = order.split(t, d_in);
            let want: Vec<f32> = Tensor::cat(vec![c, n], 1).into_data().to_vec().unwrap();
            assert_eq!(order.split_host(&w, d_in, d_out), want);
            // <split(w), g> = <w, split_grad(g)> for every w: the adjoint.
            let lhs: f32 = want.iter().zip(&g).map(|(a, b)| a * b).sum();
            let back = order.split_host_grad(&g, d_in, d_out);
            let rhs: f32 = w.iter().zip(&back).map(|(a, b)| a * b).sum();
            assert!((lhs - rhs).abs() < 1e-4, "{order:?}: {lhs} vs {rhs}");
        }
    }
}
