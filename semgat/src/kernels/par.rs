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

/// The tasks a batch of `rows` rows is cut into, `per_task` rows each (the last one shorter).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Tasks {
    rows: usize,
    per_task: usize,
}

impl Tasks {
    /// The tasks of `rows` rows, `per_task` each.
    pub(crate) fn new(rows: usize, per_task: usize) -> Self {
        Tasks {
            rows,
            per_task: per_task.max(1),
        }
    }

    /// How many tasks.
    pub(crate) fn count(self) -> usize {
        self.rows.div_ceil(self.per_task)
    }

    /// The first row of task `t`.
    pub(crate) fn start(self, t: usize) -> usize {
        t * self.per_task
    }

    /// Task `t`'s rows of a `[rows, width]` buffer.
    pub(crate) fn rows_of<T>(self, t: usize, buffer: &[T], width: usize) -> &[T] {
        let end = ((t + 1) * self.per_task).min(self.rows);
        &buffer[self.start(t) * width..end * width]
    }

    /// Every task's rows of a `[rows, width]` buffer, to write; empty slices when the buffer
    /// is empty.
    pub(crate) fn split_mut<T>(self, buffer: &mut [T], width: usize) -> Vec<&mut [T]> {
        if buffer.is_empty() {
            return (0..self.count()).map(|_| <&mut [T]>::default()).collect();
        }
        buffer.chunks_mut(self.per_task * width).collect()
    }
}
