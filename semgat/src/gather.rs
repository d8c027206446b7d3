//! The rows of each node's neighbours as one tensor, for the burn-op reference path.

use crate::kernels::knn::Neighbours;
use burn::prelude::*;

/// Gathers the rows of each node's neighbours.
///
/// # Shapes
/// - t: `[rows, C]`
/// - output: `[rows, k, C]`
pub(crate) fn gather<B: Backend>(neighbours: &Neighbours, t: Tensor<B, 2>) -> Tensor<B, 3> {
    let [rows, cols] = t.dims();
    let indices = neighbours.global();
    let idx = Tensor::<B, 1, Int>::from_data(
        TensorData::new(indices, [neighbours.local.len()]),
        &t.device(),
    );
    t.select(0, idx).reshape([rows, neighbours.k, cols])
}
