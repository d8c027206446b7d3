//! k nearest neighbours in feature space, with the reference's tie rule.
//!
//! burn's sort and top-k are not stable, so the neighbour indices are selected on the host:
//! squared Euclidean distance on the layer's input features (float32), the node itself first,
//! then the others by ascending `(distance, index)`.

use crate::host::to_host;
use burn::prelude::*;

/// Neighbour lists of a batch of graphs, as global row indices into `[batch * nodes]`.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Neighbours {
    /// `[batch * nodes * k]`: row `b * nodes + i` lists its `k` neighbours `b * nodes + j`.
    pub indices: Vec<i64>,
    /// Neighbours per node (the requested k, at most the node count).
    pub k: usize,
}

impl Neighbours {
    /// Gathers the rows of each node's neighbours.
    ///
    /// # Shapes
    /// - t: `[rows, C]`
    /// - output: `[rows, k, C]`
    pub(crate) fn gather<B: Backend>(&self, t: Tensor<B, 2>) -> Tensor<B, 3> {
        let [rows, cols] = t.dims();
        let idx = Tensor::<B, 1, Int>::from_data(
            TensorData::new(self.indices.clone(), [self.indices.len()]),
            &t.device(),
        );
        t.select(0, idx).reshape([rows, self.k, cols])
    }
}

/// The Gram matrices `x x^T` of a batch of graphs, one burn matmul.
///
/// # Shapes
/// - h: `[batch * nodes, dims]`
/// - output: `batch * nodes * nodes` values, row-major
pub(crate) fn gram<B: Backend>(h: Tensor<B, 2>, batch: usize, nodes: usize) -> Vec<f32> {
    let dims = h.dims()[1];
    let x = h.reshape([batch, nodes, dims]); // [batch, nodes, dims]
    to_host(x.clone().matmul(x.swap_dims(1, 2))) // [batch, nodes, nodes]
}

/// A key whose unsigned order is the total order of `(distance, index)`.
#[inline(always)]
fn order_key(d: f32, j: usize) -> u64 {
    let bits = d.to_bits();
    let monotone = if bits >> 31 == 1 {
        !bits
    } else {
        bits | 0x8000_0000
    };
    (u64::from(monotone) << 32) | j as u64
}

crate::host::dispatch_wide! {
    /// Selects the `k` nearest neighbours of every node of every graph from the graphs'
    /// Gram matrices (`gram` is `[batch, nodes, nodes]`).
    ///
    /// The squared distance is `G_ii + G_jj - 2 G_ij` (torch's DGCNN formula, float32).
    /// Node `i` is always its own first neighbour; the remaining `k - 1` are the nearest
    /// others, equal distances by ascending node index.
    pub(crate) fn knn_from_gram(gram: &[f32], batch: usize, nodes: usize, k: usize) -> Neighbours
        => knn_body
}

#[inline(always)]
fn knn_body(gram: &[f32], batch: usize, nodes: usize, k: usize) -> Neighbours {
    let k = k.min(nodes).max(1);
    let n = nodes;
    let mut indices = Vec::with_capacity(batch * n * k);
    let mut diag = vec![0f32; n];
    let mut dist = vec![0f32; n];
    // The k - 1 best keys so far, ascending.
    let mut best = vec![u64::MAX; k - 1];
    for b in 0..batch {
        let g = &gram[b * n * n..(b + 1) * n * n];
        for (i, d) in diag.iter_mut().enumerate() {
            *d = g[i * n + i];
        }
        for i in 0..n {
            let row = &g[i * n..(i + 1) * n];
            let gii = diag[i];
            for ((d, &gij), &gjj) in dist.iter_mut().zip(row).zip(&diag) {
                *d = (gii + gjj) - 2.0 * gij;
            }
            best.fill(u64::MAX);
            for (j, &d) in dist.iter().enumerate() {
                let key = order_key(d, j);
                if j == i || best.last().is_none_or(|&w| key >= w) {
                    continue;
                }
                // Insertion into the sorted list, dropping the worst.
                let mut at = best.len() - 1;
                while at > 0 && best[at - 1] > key {
                    best[at] = best[at - 1];
                    at -= 1;
                }
                best[at] = key;
            }
            let base = (b * n) as i64;
            indices.push(base + i as i64);
            indices.extend(
                best.iter()
                    .filter(|&&key| key != u64::MAX)
                    .map(|&key| base + (key & 0xffff_ffff) as i64),
            );
        }
    }
    Neighbours { indices, k }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The Gram matrices of `[batch, nodes, 1]` features.
    fn gram_1d(x: &[f32], batch: usize) -> Vec<f32> {
        let n = x.len() / batch;
        let mut g = Vec::new();
        for b in 0..batch {
            for i in 0..n {
                for j in 0..n {
                    g.push(x[b * n + i] * x[b * n + j]);
                }
            }
        }
        g
    }

    #[test]
    fn self_first_then_nearest_with_ties_by_ascending_index() {
        // Nodes on a line: 0, 1, -1, 2, 1 (node 4 duplicates node 1).
        let n = knn_from_gram(&gram_1d(&[0.0, 1.0, -1.0, 2.0, 1.0], 1), 1, 5, 3);
        assert_eq!(n.k, 3);
        // Node 0: itself, then 1, 2, 4 all at distance 1 -> 1 and 2 by index.
        assert_eq!(&n.indices[0..3], &[0, 1, 2]);
        // Node 1: itself, then node 4 at 0, then 0 and 3 at 1 -> 0.
        assert_eq!(&n.indices[3..6], &[1, 4, 0]);
        // Node 4: itself, then node 1 at 0, then 0.
        assert_eq!(&n.indices[12..15], &[4, 1, 0]);
    }

    #[test]
    fn indices_are_global_rows_and_k_is_clamped() {
        let n = knn_from_gram(&gram_1d(&[0.0, 5.0, 0.0, 1.0], 2), 2, 2, 10);
        assert_eq!(n.k, 2);
        assert_eq!(n.indices, vec![0, 1, 1, 0, 2, 3, 3, 2]);
    }

    #[test]
    fn negative_rounding_of_a_distance_still_orders_first() {
        assert!(order_key(-1e-7, 5) < order_key(0.0, 0));
        assert!(order_key(0.0, 1) < order_key(1e-30, 0));
        assert!(order_key(2.0, 3) < order_key(2.0, 4));
    }
}
