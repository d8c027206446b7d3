//! One graph layer (kNN, convolution, batch norm, LeakyReLU, dropout) over a whole batch,
//! forward and backward. One driver runs both convolutions (GAT and EdgeConv) through
//! [`super::conv::ConvKernel`]: the kernels run per task of graphs, and the batch norm's
//! statistics and the weight gradients are summed over the tasks in task order.

use super::buffers;
use super::conv::{ConvKernel, EdgeKernel, GatKernel, TapeWidths, TaskTape, TaskTapeMut};
use super::gat::Chunk;
use super::knn::Neighbours;
use super::norm::{NormGrad, NormMap, moments, task_rows};
use super::par::{Tasks, sum_grads_in_order, sum_in_order};
use super::pass::{Dims, Stats};
use super::plan::{BranchPlan, ConvPlan, LayerPlan, NormPlan};
use crate::dropout::Mask;
use rayon::prelude::*;

/// What a layer's forward pass keeps for its backward pass.
pub(crate) struct LayerTape {
    conv: ConvTape,
    /// The batch norm's map.
    pub map: NormMap,
}

impl LayerTape {
    /// Gives the tape's buffers back to the pool.
    pub(crate) fn recycle(self) {
        let ConvTape { y, scores, z, .. } = self.conv;
        for buffer in [y, scores, z] {
            buffers::recycle(buffer);
        }
    }
}

/// What the convolution keeps of a batch.
struct ConvTape {
    neighbours: Neighbours,
    /// `[rows, 2F']`: the projections `P | Q`.
    y: Vec<f32>,
    /// GAT: `[rows, 2H]`, the attention scores `sp | sq`.
    scores: Vec<f32>,
    /// GAT: `[rows, F']`, the convolution's output before the batch norm.
    z: Vec<f32>,
    /// EdgeConv: `[rows, F']`, the neighbour that gave each maximum.
    argmax: Vec<u16>,
}

impl ConvTape {
    /// The tape of `rows` rows with buffers of `widths`, to fill.
    fn new(neighbours: Neighbours, rows: usize, widths: TapeWidths) -> Self {
        ConvTape {
            neighbours,
            y: buffers::to_overwrite(rows * widths.y),
            scores: buffers::to_overwrite(rows * widths.scores),
            z: buffers::to_overwrite(rows * widths.z),
            argmax: vec![0u16; rows * widths.argmax],
        }
    }

    /// Task `t`'s rows of the tape.
    fn task(&self, tasks: Tasks, t: usize, widths: TapeWidths, nodes: usize) -> TaskTape<'_> {
        let k = self.neighbours.k;
        TaskTape {
            chunk: Chunk::new(nodes, k, tasks.rows_of(t, &self.neighbours.local, k)),
            y: tasks.rows_of(t, &self.y, widths.y),
            scores: tasks.rows_of(t, &self.scores, widths.scores),
            z: tasks.rows_of(t, &self.z, widths.z),
            argmax: tasks.rows_of(t, &self.argmax, widths.argmax),
        }
    }

    /// Every task's rows of the tape, to write.
    fn tasks_mut(
        &mut self,
        tasks: Tasks,
        widths: TapeWidths,
        nodes: usize,
    ) -> Vec<TaskTapeMut<'_>> {
        let (neighbours, k) = (&self.neighbours.local, self.neighbours.k);
        tasks
            .split_mut(&mut self.y, widths.y)
            .into_iter()
            .zip(tasks.split_mut(&mut self.scores, widths.scores))
            .zip(tasks.split_mut(&mut self.z, widths.z))
            .zip(tasks.split_mut(&mut self.argmax, widths.argmax))
            .enumerate()
            .map(|(t, (((y, scores), z), argmax))| TaskTapeMut {
                chunk: Chunk::new(nodes, k, tasks.rows_of(t, neighbours, k)),
                y,
                scores,
                z,
                argmax,
            })
            .collect()
    }
}

/// The map of a batch norm in training (`moments` of its input) or inference.
pub(crate) fn norm_map(
    stats: &Stats<'_>,
    norm: &NormPlan,
    params: &[f32],
    moments: impl FnOnce() -> (Vec<f32>, Vec<f32>),
) -> NormMap {
    let (mean, var) = match stats {
        Stats::Batch => moments(),
        Stats::Running(running) => {
            let r = &running[norm.index];
            (r.mean.clone(), r.var.clone())
        }
    };
    NormMap::new(
        mean,
        var,
        norm.gamma.of(params),
        norm.beta.of(params),
        norm.epsilon,
    )
}

/// Adds a batch norm's `gamma` and `beta` gradients.
pub(crate) fn add_norm_grads(norm: &NormPlan, g_beta: &[f64], g_gamma: &[f64], grads: &mut [f32]) {
    let to_f32 = |v: &[f64]| v.iter().map(|&x| x as f32).collect::<Vec<_>>();
    norm.gamma.add(grads, &to_f32(g_gamma));
    norm.beta.add(grads, &to_f32(g_beta));
}

/// The forward pass of a layer on `h` (`[rows, F]`): its output (`[rows, F']`) and tape.
pub(crate) fn forward(
    h: &[f32],
    dims: Dims,
    branch: &BranchPlan,
    layer: &LayerPlan,
    params: &[f32],
    stats: &Stats<'_>,
    mask: Option<&Mask>,
) -> (Vec<f32>, LayerTape) {
    let neighbours = Neighbours::of(h, dims.graphs, dims.nodes, layer.d_in, branch.k);
    let run = Run::new(dims, layer, params, mask);
    with_kernel(branch, layer, params, |kernel| {
        run.forward(kernel, h, neighbours, stats)
    })
}

/// The backward pass of a layer from `g_out` (`[rows, F']`): adds its parameters' gradients
/// to `grads` and returns the gradient at `h` when `want_input`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn backward(
    h: &[f32],
    dims: Dims,
    branch: &BranchPlan,
    layer: &LayerPlan,
    params: &[f32],
    tape: &LayerTape,
    g_out: &[f32],
    mask: Option<&Mask>,
    want_input: bool,
    grads: &mut [f32],
) -> Option<Vec<f32>> {
    let run = Run::new(dims, layer, params, mask);
    with_kernel(branch, layer, params, |kernel| {
        run.backward(kernel, h, tape, g_out, want_input, grads)
    })
}

/// Runs `f` with the kernel of `layer`'s convolution.
fn with_kernel<R>(
    branch: &BranchPlan,
    layer: &LayerPlan,
    params: &[f32],
    f: impl FnOnce(&dyn ConvKernel) -> R,
) -> R {
    match layer.conv {
        ConvPlan::Gat { weights, a, shape } => {
            f(&GatKernel::new(branch, layer, weights, a, shape, params))
        }
        ConvPlan::Edge { weight } => f(&EdgeKernel::new(branch, layer, weight, params)),
    }
}

/// One layer over one batch: what the driver's passes share.
struct Run<'a> {
    dims: Dims,
    layer: &'a LayerPlan,
    params: &'a [f32],
    mask: Option<&'a Mask>,
}

impl<'a> Run<'a> {
    /// A layer of `dims` graphs with parameters `params` and dropout `mask`.
    fn new(dims: Dims, layer: &'a LayerPlan, params: &'a [f32], mask: Option<&'a Mask>) -> Self {
        Run {
            dims,
            layer,
            params,
            mask,
        }
    }

    /// The batch's rows cut into tasks of graphs.
    fn tasks(&self) -> Tasks {
        Tasks::new(self.dims.rows(), task_rows(self.dims.nodes))
    }

    /// The mask from task `t`'s first output element on.
    fn task_mask(&self, tasks: Tasks, t: usize) -> Option<(&Mask, usize)> {
        self.mask.map(|m| (m, tasks.start(t) * self.layer.d_out))
    }

    /// Convolution per task, the batch norm's map from every task's sums, output per task.
    fn forward(
        &self,
        kernel: &dyn ConvKernel,
        h: &[f32],
        neighbours: Neighbours,
        stats: &Stats<'_>,
    ) -> (Vec<f32>, LayerTape) {
        let (rows, d_in, d_out) = (self.dims.rows(), self.layer.d_in, self.layer.d_out);
        let (tasks, widths, nodes) = (self.tasks(), kernel.widths(), self.dims.nodes);
        let count = kernel.norm_count(rows, neighbours.k);
        let mut conv = ConvTape::new(neighbours, rows, widths);
        conv.tasks_mut(tasks, widths, nodes)
            .into_par_iter()
            .enumerate()
            .for_each(|(t, tape)| kernel.convolve(tasks.rows_of(t, h, d_in), tape));
        let map = norm_map(stats, &self.layer.norm, self.params, || {
            moments(d_out, count, |centre, power| {
                (0..tasks.count())
                    .into_par_iter()
                    .map(|t| kernel.centred_sums(conv.task(tasks, t, widths, nodes), centre, power))
                    .collect()
            })
        });
        let mut out = buffers::to_overwrite(rows * d_out);
        conv.tasks_mut(tasks, widths, nodes)
            .into_par_iter()
            .zip(tasks.split_mut(&mut out, d_out))
            .enumerate()
            .for_each(|(t, (tape, out))| {
                kernel.output(tape, &map, self.task_mask(tasks, t), out);
            });
        (out, LayerTape { conv, map })
    }

    /// The norm's gradient sums per task, summed in task order, then the backward pass per
    /// task and the weight gradients summed in task order.
    fn backward(
        &self,
        kernel: &dyn ConvKernel,
        h: &[f32],
        tape: &LayerTape,
        g_out: &[f32],
        want_input: bool,
        grads: &mut [f32],
    ) -> Option<Vec<f32>> {
        let (rows, d_in, d_out) = (self.dims.rows(), self.layer.d_in, self.layer.d_out);
        let (tasks, widths, nodes) = (self.tasks(), kernel.widths(), self.dims.nodes);
        let map = &tape.map;
        let task = |t| tape.conv.task(tasks, t, widths, nodes);
        let sums: Vec<(Vec<f64>, Vec<f64>)> = (0..tasks.count())
            .into_par_iter()
            .map(|t| {
                let g = tasks.rows_of(t, g_out, d_out);
                kernel.grad_sums(task(t), map, g, self.task_mask(tasks, t))
            })
            .collect();
        let (gb, gg): (Vec<_>, Vec<_>) = sums.into_iter().unzip();
        let (g_beta, g_gamma) = (sum_in_order(gb, d_out), sum_in_order(gg, d_out));
        add_norm_grads(&self.layer.norm, &g_beta, &g_gamma, grads);
        let gamma = self.layer.norm.gamma.of(self.params);
        let count = kernel.norm_count(rows, tape.conv.neighbours.k);
        let grad = NormGrad::new(map, gamma, &g_beta, &g_gamma, count);
        let mut g_h = want_input.then(|| buffers::zeroed(rows * d_in));
        let g_h_parts: Vec<Option<&mut [f32]>> = match g_h.as_mut() {
            Some(g_h) => tasks.split_mut(g_h, d_in).into_iter().map(Some).collect(),
            None => (0..tasks.count()).map(|_| None).collect(),
        };
        let parts = g_h_parts
            .into_par_iter()
            .enumerate()
            .map(|(t, g_h)| {
                let (h, g) = (tasks.rows_of(t, h, d_in), tasks.rows_of(t, g_out, d_out));
                let mask = self.task_mask(tasks, t);
                kernel.backward(h, task(t), map, &grad, g, mask, g_h)
            })
            .collect();
        kernel.add_grads(sum_grads_in_order(parts), grads);
        g_h
    }
}
