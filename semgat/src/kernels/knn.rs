//! k nearest neighbours in feature space, with the reference's tie rule.
//!
//! burn's sort and top-k are not stable, so the neighbour indices are selected on the host:
//! squared Euclidean distance on the layer's input features (float32, torch's DGCNN formula
//! `G_ii + G_jj - 2 G_ij` from the graph's Gram matrix), the node itself first, then the others
//! by ascending `(distance, index)`. Both the fused kernels and the burn-op reference use this
//! selection, so they see the same graph.

use super::gemm::{Operand, matmul};
use rayon::prelude::*;

/// Neighbour lists of a batch of graphs.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Neighbours {
    /// `[batch * nodes * k]`: node `i` of graph `b` lists its `k` neighbours as node indices
    /// within the graph, at `(b * nodes + i) * k`.
    pub local: Vec<u32>,
    /// Neighbours per node (the requested k, at most the node count).
    pub k: usize,
    /// Nodes per graph.
    pub nodes: usize,
}

impl Neighbours {
    /// The neighbours of every node of a batch of graphs with features `h`
    /// (`[batch * nodes, dims]`, row-major).
    pub(crate) fn of(h: &[f32], batch: usize, nodes: usize, dims: usize, k: usize) -> Self {
        let k = k.min(nodes).max(1);
        let mut local = vec![0u32; batch * nodes * k];
        if nodes > 0 {
            local
                .par_chunks_mut(nodes * k)
                .zip(h.par_chunks(nodes * dims))
                .for_each_init(
                    || vec![0f32; nodes * nodes],
                    |gram, (out, x)| {
                        matmul(
                            gram,
                            Operand::new(x, nodes, dims),
                            Operand::transposed(x, dims, nodes),
                            false,
                        );
                        select(gram, nodes, k, out);
                    },
                );
        }
        Neighbours { local, k, nodes }
    }

    /// The neighbours of every node as global rows `b * nodes + j` of the batch.
    pub(crate) fn global(&self) -> Vec<i64> {
        let per_graph = (self.nodes * self.k).max(1);
        self.local
            .iter()
            .enumerate()
            .map(|(at, &j)| ((at / per_graph) * self.nodes) as i64 + i64::from(j))
            .collect()
    }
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

crate::simd::dispatch_wide! {
    /// Selects the `k` nearest neighbours of every node of one graph from its Gram matrix
    /// (`[n, n]`, `n` nodes) into `out` (`[n, k]`).
    fn select(gram: &[f32], n: usize, k: usize, out: &mut [u32]) {
        let diag: Vec<f32> = (0..n).map(|i| gram[i * n + i]).collect();
        let mut keys = vec![0u64; n];
        // The insertion loop's list, for a `k` beyond the branch-free selection.
        let mut listed = vec![u64::MAX; if k - 1 > KEPT { k - 1 } else { 0 }];
        for (i, out) in out.chunks_exact_mut(k).enumerate() {
            let row = &gram[i * n..(i + 1) * n];
            let gii = diag[i];
            for (j, (key, (&gij, &gjj))) in keys.iter_mut().zip(row.iter().zip(&diag)).enumerate() {
                *key = order_key((gii + gjj) - 2.0 * gij, j);
            }
            // The node itself is listed first, not selected.
            keys[i] = u64::MAX;
            out[0] = i as u32;
            let kept;
            let best: &[u64] = if listed.is_empty() {
                kept = smallest_sorted(&keys);
                &kept
            } else {
                listed.fill(u64::MAX);
                for &key in &keys {
                    insert(&mut listed, key);
                }
                &listed
            };
            for (o, &key) in out[1..].iter_mut().zip(best) {
                *o = (key & 0xffff_ffff) as u32;
            }
        }
    }
}

/// The most neighbours (besides the node itself) the branch-free selection keeps; a larger
/// `k` takes the insertion loop.
const KEPT: usize = 16;

/// The [`KEPT`] smallest of `keys`, ascending (padded with `u64::MAX`), without a branch on
/// the data: each key goes into the sorted list as `best[m] = max(best[m - 1], min(best[m],
/// key))`, which keeps the list sorted and drops the largest.
#[inline(always)]
fn smallest_sorted(keys: &[u64]) -> [u64; KEPT] {
    let mut best = [u64::MAX; KEPT];
    for &key in keys {
        let mut below = [0u64; KEPT];
        below[1..].copy_from_slice(&best[..KEPT - 1]);
        for (b, &p) in best.iter_mut().zip(&below) {
            *b = p.max((*b).min(key));
        }
    }
    best
}

/// Inserts `key` into the ascending list `best`, dropping its largest.
fn insert(best: &mut [u64], key: u64) {
    if best.last().is_none_or(|&w| key >= w) {
        return;
    }
    let mut at = best.len() - 1;
    while at > 0 && best[at - 1] > key {
        best[at] = best[at - 1];
        at -= 1;
    }
    best[at] = key;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn self_first_then_nearest_with_ties_by_ascending_index() {
        // Nodes on a line: 0, 1, -1, 2, 1 (node 4 duplicates node 1).
        let n = Neighbours::of(&[0.0, 1.0, -1.0, 2.0, 1.0], 1, 5, 1, 3);
        assert_eq!(n.k, 3);
        // Node 0: itself, then 1, 2, 4 all at distance 1 -> 1 and 2 by index.
        assert_eq!(&n.local[0..3], &[0, 1, 2]);
        // Node 1: itself, then node 4 at 0, then 0 and 3 at 1 -> 0.
        assert_eq!(&n.local[3..6], &[1, 4, 0]);
        // Node 4: itself, then node 1 at 0, then 0.
        assert_eq!(&n.local[12..15], &[4, 1, 0]);
    }

    #[test]
    fn global_rows_add_the_graph_offset_and_k_is_clamped() {
        let n = Neighbours::of(&[0.0, 5.0, 0.0, 1.0], 2, 2, 1, 10);
        assert_eq!(n.k, 2);
        assert_eq!(n.local, vec![0, 1, 1, 0, 0, 1, 1, 0]);
        assert_eq!(n.global(), vec![0, 1, 1, 0, 2, 3, 3, 2]);
    }

    #[test]
    fn both_selections_agree_with_a_sort() {
        // Random features with repeated values (ties), k on both sides of the branch-free
        // selection's capacity.
        let mut state = 7u64;
        let mut next = || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1);
            ((state >> 33) % 5) as f32
        };
        let (nodes, dims) = (40, 2);
        let h: Vec<f32> = (0..nodes * dims).map(|_| next()).collect();
        for k in [2, 10, KEPT + 1, KEPT + 2, 30] {
            let n = Neighbours::of(&h, 1, nodes, dims, k);
            for i in 0..nodes {
                let d = |j: usize| -> f32 {
                    (0..dims)
                        .map(|c| (h[i * dims + c] - h[j * dims + c]).powi(2))
                        .sum()
                };
                let mut others: Vec<usize> = (0..nodes).filter(|&j| j != i).collect();
                others.sort_by(|&a, &b| d(a).total_cmp(&d(b)).then(a.cmp(&b)));
                let expected: Vec<u32> = std::iter::once(i)
                    .chain(others)
                    .take(k)
                    .map(|j| j as u32)
                    .collect();
                assert_eq!(
                    &n.local[i * k..(i + 1) * k],
                    &expected[..],
                    "k {k}, node {i}"
                );
            }
        }
    }

    #[test]
    fn negative_rounding_of_a_distance_still_orders_first() {
        assert!(order_key(-1e-7, 5) < order_key(0.0, 0));
        assert!(order_key(0.0, 1) < order_key(1e-30, 0));
        assert!(order_key(2.0, 3) < order_key(2.0, 4));
    }
}
