//! One graph layer (kNN, convolution, batch norm, LeakyReLU, dropout) over a whole batch,
//! forward and backward: the convolution runs per task of graphs, the batch norm's
//! statistics and weight gradients are summed over the tasks in task order.

use super::activation::SLOPE;
use super::buffers;
use super::edge;
use super::gat::{self, Chunk};
use super::knn::Neighbours;
use super::norm::{
    NormGrad, NormMap, batch_moments, normalise, row_grad_sums, row_input_grad, task_rows,
};
use super::par::{sum_grads_in_order, sum_in_order};
use super::pass::{Dims, Stats};
use super::plan::{BranchPlan, ConvPlan, LayerPlan, NormPlan};
use crate::dropout::Mask;
use rayon::prelude::*;

/// What a layer's forward pass keeps for its backward pass.
pub(crate) struct LayerTape {
    pub neighbours: Neighbours,
    /// `[rows, 2F']`: the projections `P | Q`.
    pub y: Vec<f32>,
    /// GAT: `[rows, 2H]`, the attention scores `sp | sq`.
    pub scores: Vec<f32>,
    /// GAT: `[rows, F']`, the convolution's output before the batch norm.
    pub z: Vec<f32>,
    /// EdgeConv: `[rows, F']`, the neighbour that gave each maximum.
    pub argmax: Vec<u16>,
    /// The batch norm's map.
    pub map: NormMap,
}

impl LayerTape {
    /// Gives the tape's buffers back to the pool.
    pub(crate) fn recycle(self) {
        for buffer in [self.y, self.scores, self.z] {
            buffers::recycle(buffer);
        }
    }
}

const SLOPE_F32: f32 = SLOPE as f32;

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

/// The convolution's per-node transform `[W_c | W_n]` (`[F, 2F']`).
fn transform(branch: &BranchPlan, layer: &LayerPlan, params: &[f32]) -> Vec<f32> {
    let (d_in, d_out) = (layer.d_in, layer.d_out);
    match layer.conv {
        ConvPlan::Gat { weights, .. } => branch.order.split_host(weights.of(params), d_in, d_out),
        ConvPlan::Edge { weight } => {
            // torch's [F', 2F] to [2F, F'].
            let w = weight.of(params);
            let t: Vec<f32> = (0..2 * d_in * d_out)
                .map(|i| w[(i % d_out) * 2 * d_in + i / d_out])
                .collect();
            branch.order.split_host(&t, d_in, d_out)
        }
    }
}

/// Adds the gradient of the convolution's weight from the gradient at its transform.
fn add_transform_grad(branch: &BranchPlan, layer: &LayerPlan, g_cat: &[f32], grads: &mut [f32]) {
    let (d_in, d_out) = (layer.d_in, layer.d_out);
    let g = branch.order.split_host_grad(g_cat, d_in, d_out); // [2F, F']
    match layer.conv {
        ConvPlan::Gat { weights, .. } => weights.add(grads, &g),
        ConvPlan::Edge { weight } => {
            let t: Vec<f32> = (0..2 * d_in * d_out)
                .map(|i| g[(i % (2 * d_in)) * d_out + i / (2 * d_in)])
                .collect();
            weight.add(grads, &t);
        }
    }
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
    let (rows, n, d_in, d_out) = (dims.rows(), dims.nodes, layer.d_in, layer.d_out);
    let neighbours = Neighbours::of(h, dims.graphs, n, d_in, branch.k);
    let k = neighbours.k;
    let tr = task_rows(n);
    let w_cat = transform(branch, layer, params);
    let mut y = buffers::to_overwrite(rows * 2 * d_out);
    let mut out = buffers::to_overwrite(rows * d_out);
    let chunks = |nb| Chunk::new(n, k, nb);
    let tape = match layer.conv {
        ConvPlan::Gat { a, shape, .. } => {
            let w_cat = shape.head_minor(&w_cat);
            let mut scores = buffers::to_overwrite(rows * 2 * shape.heads);
            let mut z = buffers::to_overwrite(rows * d_out);
            h.par_chunks(tr * d_in)
                .zip(y.par_chunks_mut(tr * 2 * d_out))
                .zip(scores.par_chunks_mut(tr * 2 * shape.heads))
                .zip(z.par_chunks_mut(tr * d_out))
                .zip(neighbours.local.par_chunks(tr * k))
                .for_each(|((((h, y), s), z), nb)| {
                    gat::forward(
                        h,
                        shape,
                        &w_cat,
                        a.of(params),
                        chunks(nb),
                        SLOPE_F32,
                        y,
                        s,
                        z,
                    );
                });
            let map = norm_map(stats, &layer.norm, params, || batch_moments(&z, d_out, tr));
            z.par_chunks(tr * d_out)
                .zip(out.par_chunks_mut(tr * d_out))
                .enumerate()
                .for_each(|(t, (z, o))| {
                    normalise(z, &map, SLOPE_F32, mask.map(|m| (m, t * tr * d_out)), o);
                });
            LayerTape {
                neighbours,
                y,
                scores,
                z,
                argmax: Vec::new(),
                map,
            }
        }
        ConvPlan::Edge { .. } => {
            h.par_chunks(tr * d_in)
                .zip(y.par_chunks_mut(tr * 2 * d_out))
                .for_each(|(h, y)| edge::project(h, d_in, &w_cat, y));
            let edges = (rows * k) as f64;
            let sums = |centre: &[f32], power: u8| -> Vec<f32> {
                let parts = y
                    .par_chunks(tr * 2 * d_out)
                    .zip(neighbours.local.par_chunks(tr * k))
                    .map(|(y, nb)| edge::edge_sums(y, chunks(nb), centre, power))
                    .collect();
                sum_in_order(parts, d_out)
                    .iter()
                    .map(|s| (s / edges.max(1.0)) as f32)
                    .collect()
            };
            let map = norm_map(stats, &layer.norm, params, || {
                let mean = sums(&vec![0f32; d_out], 1);
                let var = sums(&mean, 2);
                (mean, var)
            });
            let mut argmax = vec![0u16; rows * d_out];
            y.par_chunks(tr * 2 * d_out)
                .zip(neighbours.local.par_chunks(tr * k))
                .zip(out.par_chunks_mut(tr * d_out))
                .zip(argmax.par_chunks_mut(tr * d_out))
                .enumerate()
                .for_each(|(t, (((y, nb), o), am))| {
                    let mask = mask.map(|m| (m, t * tr * d_out));
                    edge::max_out(y, chunks(nb), &map, SLOPE_F32, mask, o, am);
                });
            LayerTape {
                neighbours,
                y,
                scores: Vec::new(),
                z: Vec::new(),
                argmax,
                map,
            }
        }
    };
    (out, tape)
}

/// Per-task slices of an optional `[rows, width]` buffer.
fn task_slices(
    buf: &mut Option<Vec<f32>>,
    task_len: usize,
    tasks: usize,
) -> Vec<Option<&mut [f32]>> {
    match buf {
        Some(v) => v.chunks_mut(task_len.max(1)).map(Some).collect(),
        None => (0..tasks).map(|_| None).collect(),
    }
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
    let (rows, n, d_in, d_out) = (dims.rows(), dims.nodes, layer.d_in, layer.d_out);
    let k = tape.neighbours.k;
    let tr = task_rows(n);
    let tasks = rows.div_ceil(tr);
    let w_cat = transform(branch, layer, params);
    let gamma = layer.norm.gamma.of(params);
    let mut g_h = want_input.then(|| buffers::zeroed(rows * d_in));
    let chunks = |nb| Chunk::new(n, k, nb);
    let map = &tape.map;
    let parts: Vec<Vec<Vec<f32>>> = match layer.conv {
        ConvPlan::Gat { a, shape, .. } => {
            let w_cat = shape.head_minor(&w_cat);
            let (g_beta, g_gamma) = row_grad_sums(&tape.z, g_out, map, SLOPE_F32, mask, tr);
            add_norm_grads(&layer.norm, &g_beta, &g_gamma, grads);
            let grad = NormGrad::new(map, gamma, &g_beta, &g_gamma, rows);
            let (wy, ws) = (2 * d_out, 2 * shape.heads);
            task_slices(&mut g_h, tr * d_in, tasks)
                .into_par_iter()
                .enumerate()
                .map(|(t, g_h)| {
                    let rows_t = tr.min(rows - t * tr);
                    let r0 = t * tr;
                    let z = &tape.z[r0 * d_out..(r0 + rows_t) * d_out];
                    let g = &g_out[r0 * d_out..(r0 + rows_t) * d_out];
                    let mut g_z = vec![0f32; rows_t * d_out];
                    let mask = mask.map(|m| (m, r0 * d_out));
                    row_input_grad(z, g, map, &grad, SLOPE_F32, mask, &mut g_z);
                    let mut g_w = vec![0f32; d_in * 2 * d_out];
                    let mut g_a = vec![0f32; shape.channels * shape.heads];
                    let saved = gat::Saved {
                        y: &tape.y[r0 * wy..(r0 + rows_t) * wy],
                        scores: &tape.scores[r0 * ws..(r0 + rows_t) * ws],
                        z,
                    };
                    let nb = &tape.neighbours.local[r0 * k..(r0 + rows_t) * k];
                    let grads = gat::Grads {
                        h: g_h,
                        w: &mut g_w,
                        a: &mut g_a,
                    };
                    let h = &h[r0 * d_in..(r0 + rows_t) * d_in];
                    gat::backward(
                        h,
                        saved,
                        &g_z,
                        shape,
                        &w_cat,
                        a.of(params),
                        chunks(nb),
                        SLOPE_F32,
                        grads,
                    );
                    vec![g_w, g_a]
                })
                .collect()
        }
        ConvPlan::Edge { .. } => {
            let sums: Vec<(Vec<f64>, Vec<f64>)> = (0..tasks)
                .into_par_iter()
                .map(|t| {
                    let (r0, r1) = (t * tr, ((t + 1) * tr).min(rows));
                    edge::grad_sums(
                        &tape.y[r0 * 2 * d_out..r1 * 2 * d_out],
                        chunks(&tape.neighbours.local[r0 * k..r1 * k]),
                        map,
                        &tape.argmax[r0 * d_out..r1 * d_out],
                        &g_out[r0 * d_out..r1 * d_out],
                        SLOPE_F32,
                        mask.map(|m| (m, r0 * d_out)),
                    )
                })
                .collect();
            let (gb, gg): (Vec<_>, Vec<_>) = sums.into_iter().unzip();
            let (g_beta, g_gamma) = (sum_in_order(gb, d_out), sum_in_order(gg, d_out));
            add_norm_grads(&layer.norm, &g_beta, &g_gamma, grads);
            let grad = NormGrad::new(map, gamma, &g_beta, &g_gamma, rows * k);
            task_slices(&mut g_h, tr * d_in, tasks)
                .into_par_iter()
                .enumerate()
                .map(|(t, g_h)| {
                    let (r0, r1) = (t * tr, ((t + 1) * tr).min(rows));
                    let mut g_w = vec![0f32; d_in * 2 * d_out];
                    edge::backward(
                        &h[r0 * d_in..r1 * d_in],
                        d_in,
                        &tape.y[r0 * 2 * d_out..r1 * 2 * d_out],
                        &w_cat,
                        chunks(&tape.neighbours.local[r0 * k..r1 * k]),
                        map,
                        &grad,
                        &tape.argmax[r0 * d_out..r1 * d_out],
                        &g_out[r0 * d_out..r1 * d_out],
                        SLOPE_F32,
                        mask.map(|m| (m, r0 * d_out)),
                        edge::EdgeGrads {
                            h: g_h,
                            w_cat: &mut g_w,
                        },
                    );
                    vec![g_w]
                })
                .collect()
        }
    };
    let mut total = sum_grads_in_order(parts).into_iter();
    if let Some(g_w) = total.next() {
        let g_w = match layer.conv {
            // The kernels' columns are head-minor.
            ConvPlan::Gat { shape, .. } => shape.layer_order(&g_w),
            ConvPlan::Edge { .. } => g_w,
        };
        add_transform_grad(branch, layer, &g_w, grads);
    }
    if let (ConvPlan::Gat { a, .. }, Some(g_a)) = (layer.conv, total.next()) {
        a.add(grads, &g_a);
    }
    g_h
}
