//! k nearest neighbours in feature space, with the reference's tie rule.
//!
//! burn's sort and top-k are not stable, so the neighbour indices are selected on the host:
//! squared Euclidean distance on the layer's input features (float32), the node itself first,
//! then the others by ascending `(distance, index)`.

/// Neighbour lists of a batch of graphs, as global row indices into `[batch * nodes]`.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Neighbours {
    /// `[batch * nodes * k]`: row `b * nodes + i` lists its `k` neighbours `b * nodes + j`.
    pub indices: Vec<i64>,
    /// Neighbours per node (the requested k, at most the node count).
    pub k: usize,
}

/// Selects the `k` nearest neighbours of every node of every graph.
///
/// `features` is `[batch, nodes, dims]` row-major. Node `i` is always its own first neighbour;
/// the remaining `k - 1` are the nearest others, equal distances by ascending node index.
pub(crate) fn knn(
    features: &[f32],
    batch: usize,
    nodes: usize,
    dims: usize,
    k: usize,
) -> Neighbours {
    let k = k.min(nodes).max(1);
    let mut indices = Vec::with_capacity(batch * nodes * k);
    let mut norms = vec![0f32; nodes];
    // Best (distance, index) pairs found so far, ascending; fixed capacity k - 1.
    let mut best: Vec<(f32, usize)> = Vec::with_capacity(k);
    for b in 0..batch {
        let graph = &features[b * nodes * dims..(b + 1) * nodes * dims];
        for (i, norm) in norms.iter_mut().enumerate() {
            *norm = graph[i * dims..(i + 1) * dims].iter().map(|v| v * v).sum();
        }
        for i in 0..nodes {
            let xi = &graph[i * dims..(i + 1) * dims];
            best.clear();
            for j in 0..nodes {
                if j == i {
                    continue;
                }
                let xj = &graph[j * dims..(j + 1) * dims];
                let d = squared_distance(xi, xj, norms[i], norms[j]);
                // Strictly smaller only: an equal distance keeps the lower index first.
                if best.len() == k - 1 && best.last().is_none_or(|w| d >= w.0) {
                    continue;
                }
                let at = best.partition_point(|e| e.0 <= d);
                if best.len() == k - 1 {
                    best.pop();
                }
                best.insert(at, (d, j));
            }
            let row = (b * nodes) as i64;
            indices.push(row + i as i64);
            indices.extend(best.iter().map(|&(_, j)| row + j as i64));
        }
    }
    Neighbours { indices, k }
}

/// Squared Euclidean distance of two feature vectors.
#[inline]
fn squared_distance(a: &[f32], b: &[f32], _na: f32, _nb: f32) -> f32 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn self_first_then_nearest_with_ties_by_ascending_index() {
        // Nodes on a line: 0, 1, -1, 2, 1 (node 4 duplicates node 1).
        let f = [0.0, 1.0, -1.0, 2.0, 1.0];
        let n = knn(&f, 1, 5, 1, 3);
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
        let f = [0.0, 5.0, 0.0, 1.0];
        let n = knn(&f, 2, 2, 1, 10);
        assert_eq!(n.k, 2);
        assert_eq!(n.indices, vec![0, 1, 1, 0, 2, 3, 3, 2]);
    }
}
