//! Work splitting of the fused kernels.
//!
//! Work is cut into tasks of a fixed number of graphs, never into one task per thread, and
//! every sum over graphs (weight gradients, batch statistics) adds the tasks' partial sums in
//! task order: a run gives the same bits whatever the thread count.

/// Graphs per parallel task.
pub(crate) const GRAPHS_PER_TASK: usize = 4;

/// Adds per-task partial sums in task order.
pub(crate) fn sum_in_order<T: Copy + Default + std::ops::AddAssign>(
    parts: Vec<Vec<T>>,
    len: usize,
) -> Vec<T> {
    let mut total = vec![T::default(); len];
    for part in parts {
        for (t, p) in total.iter_mut().zip(part) {
            *t += p;
        }
    }
    total
}

/// Per-task partial gradients of a layer's parameters: one buffer per parameter.
pub(crate) fn sum_grads_in_order(parts: Vec<Vec<Vec<f32>>>) -> Vec<Vec<f32>> {
    let mut parts = parts.into_iter();
    let Some(mut total) = parts.next() else {
        return Vec::new();
    };
    for part in parts {
        for (t, p) in total.iter_mut().zip(part) {
            for (a, b) in t.iter_mut().zip(p) {
                *a += b;
            }
        }
    }
    total
}
