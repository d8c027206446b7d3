//! The whole encoder on the fused kernels: branches, fusion, graph embedding, forward and
//! backward, on a batch held on the host.

use super::activation::SLOPE;
use super::attention::{self, AttentionGrads, AttentionSaved, AttentionWeights, Graphs};
use super::buffers;
use super::gemm::{Operand, matmul};
use super::layers::{self, LayerTape, add_norm_grads, norm_map};
use super::norm::{
    NormGrad, NormMap, batch_moments, normalise, row_grad_sums, row_input_grad, task_rows,
};
use super::par::{GRAPHS_PER_TASK, sum_grads_in_order};
use super::plan::{AttentionPlan, FusionPlan, Input, Plan, PoolingPlan, Slot};
use super::pooling::{context, node_mean, pool, pool_backward};
use crate::dropout::{Dropout, Mask, Site};
use crate::{Error, Result};
use rayon::prelude::*;

const SLOPE_F32: f32 = SLOPE as f32;

/// The shape of a batch.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Dims {
    /// Graphs.
    pub graphs: usize,
    /// Nodes per graph.
    pub nodes: usize,
}

impl Dims {
    /// Node rows of the batch.
    pub(crate) fn rows(&self) -> usize {
        self.graphs * self.nodes
    }
}

/// A batch of graphs on the host: each input `[rows, channels]`, row-major.
#[derive(Clone, Debug)]
pub(crate) struct HostInput {
    pub dims: Dims,
    /// The geometry input and its channels, when the model has a geometry branch.
    pub geometry: Option<(Vec<f32>, usize)>,
    pub centroid: (Vec<f32>, usize),
    pub one_hot: (Vec<f32>, usize),
}

impl HostInput {
    /// The graphs `range` of the batch.
    fn graphs(&self, range: std::ops::Range<usize>) -> HostInput {
        let n = self.dims.nodes;
        let rows = |(x, channels): &(Vec<f32>, usize)| {
            (
                x[range.start * n * channels..range.end * n * channels].to_vec(),
                *channels,
            )
        };
        HostInput {
            dims: Dims {
                graphs: range.len(),
                nodes: n,
            },
            geometry: self.geometry.as_ref().map(rows),
            centroid: rows(&self.centroid),
            one_hot: rows(&self.one_hot),
        }
    }

    fn get(&self, input: Input) -> Option<&(Vec<f32>, usize)> {
        match input {
            Input::Geometry => self.geometry.as_ref(),
            Input::Centroid => Some(&self.centroid),
            Input::OneHot => Some(&self.one_hot),
        }
    }
}

/// Running statistics of a batch norm.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct RunningStats {
    pub mean: Vec<f32>,
    pub var: Vec<f32>,
}

/// Where the batch norms take their statistics.
pub(crate) enum Stats<'a> {
    /// The batch's (training).
    Batch,
    /// The running statistics, per norm (inference).
    Running(&'a [RunningStats]),
}

/// What a forward pass keeps for the backward pass (one batch of activations).
pub(crate) struct Tape {
    dims: Dims,
    dropout: Option<Dropout>,
    /// Per branch: the input of every layer, then the branch's output.
    outputs: Vec<Vec<Vec<f32>>>,
    layers: Vec<Vec<LayerTape>>,
    /// `[rows, sum of branch widths]`: the branches' outputs side by side.
    fused_input: Vec<f32>,
    fusion: FusionTape,
    /// `[rows, d]`: the node embeddings.
    nodes: Vec<f32>,
    pooling: PoolingTape,
}

impl Drop for Tape {
    /// Gives the activations back to the pool for the next pass.
    fn drop(&mut self) {
        let take = std::mem::take::<Vec<f32>>;
        for buffer in self.outputs.drain(..).flatten() {
            buffers::recycle(buffer);
        }
        for layer in self.layers.drain(..).flatten() {
            layer.recycle();
        }
        let fusion = match &mut self.fusion {
            FusionTape::Attention { qkv, ctx } => [take(qkv), take(ctx)],
            FusionTape::Conv { z, .. } => [take(z), Vec::new()],
        };
        let pooling = self.pooling.attention.take().map(|(q, c)| [q, c]);
        let rest = [take(&mut self.fused_input), take(&mut self.nodes)];
        for buffer in fusion
            .into_iter()
            .chain(rest)
            .chain(pooling.into_iter().flatten())
        {
            buffers::recycle(buffer);
        }
    }
}

enum FusionTape {
    Attention { qkv: Vec<f32>, ctx: Vec<f32> },
    Conv { z: Vec<f32>, map: NormMap },
}

struct PoolingTape {
    /// Attention pooling: queries, keys, values and context.
    attention: Option<(Vec<f32>, Vec<f32>)>,
    /// SimGNN: `[graphs, d]`, the node means.
    means: Vec<f32>,
    /// `[graphs, d]`: the contexts.
    contexts: Vec<f32>,
    /// `[rows]`: the node weights.
    weights: Vec<f32>,
}

/// The result of a forward pass.
pub(crate) struct Forward {
    /// `[graphs, d]`: the graph vectors.
    pub vectors: Vec<f32>,
    /// Training: each batch norm's batch statistics, in norm order.
    pub batch_stats: Vec<RunningStats>,
    pub tape: Tape,
}

/// The folded output projection of the attention fusion: average pooling of the features
/// with window `window` after the projection is one `[E, E / window]` projection.
fn folded(att: &AttentionPlan, window: usize, params: &[f32]) -> (Vec<f32>, Vec<f32>) {
    let (w, b) = (att.out_w.of(params), att.out_b.of(params));
    let e = att.e;
    let d = e / window;
    let scale = 1.0 / window as f32;
    let mut out_w = vec![0f32; e * d];
    for (row_in, row_out) in w.chunks_exact(e).zip(out_w.chunks_exact_mut(d)) {
        for (t, o) in row_out.iter_mut().enumerate() {
            *o = row_in[t * window..(t + 1) * window].iter().sum::<f32>() * scale;
        }
    }
    let out_b = (0..d)
        .map(|t| b[t * window..(t + 1) * window].iter().sum::<f32>() * scale)
        .collect();
    (out_w, out_b)
}

/// The gradients at the unfolded output projection from those at the folded one.
fn add_unfolded(att: &AttentionPlan, window: usize, g_w: &[f32], g_b: &[f32], grads: &mut [f32]) {
    let d = att.e / window;
    let scale = 1.0 / window as f32;
    let unfold = |g: &[f32]| -> Vec<f32> {
        (0..g.len() * window)
            .map(|f| g[(f / (d * window)) * d + (f % (d * window)) / window] * scale)
            .collect()
    };
    att.out_w.add(grads, &unfold(g_w));
    att.out_b.add(grads, &unfold(g_b));
}

fn weights_of<'a>(
    att: &AttentionPlan,
    params: &'a [f32],
    out: (&'a [f32], &'a [f32]),
    e_out: usize,
) -> AttentionWeights<'a> {
    AttentionWeights {
        in_w: att.in_w.of(params),
        in_b: att.in_b.of(params),
        out_w: out.0,
        out_b: out.1,
        e: att.e,
        e_out,
        heads: att.heads,
    }
}

/// Runs a self-attention on `x` (`[rows, E]`) into `out` (`[rows, E_out]`), keeping its tape.
fn attention_forward(
    x: &[f32],
    dims: Dims,
    w: AttentionWeights<'_>,
    mask: Option<&Mask>,
    out: &mut [f32],
) -> (Vec<f32>, Vec<f32>) {
    let rows = dims.rows();
    let tr = task_rows(dims.nodes);
    let mut qkv = buffers::to_overwrite(rows * 3 * w.e);
    let mut ctx = buffers::to_overwrite(rows * w.e);
    x.par_chunks(tr * w.e)
        .zip(qkv.par_chunks_mut(tr * 3 * w.e))
        .zip(ctx.par_chunks_mut(tr * w.e))
        .zip(out.par_chunks_mut(tr * w.e_out))
        .enumerate()
        .for_each(|(t, (((x, qkv), ctx), out))| {
            let graphs = Graphs {
                nodes: dims.nodes,
                mask: mask.map(|m| (m, t * GRAPHS_PER_TASK)),
            };
            attention::forward(x, w, graphs, AttentionSaved { qkv, ctx }, out);
        });
    (qkv, ctx)
}

/// The backward pass of [`attention_forward`]: returns the gradients at `x` and at the
/// parameters `[in_w, in_b, out_w, out_b]`.
fn attention_backward(
    x: &[f32],
    saved: (&[f32], &[f32]),
    dims: Dims,
    w: AttentionWeights<'_>,
    mask: Option<&Mask>,
    g_out: &[f32],
) -> (Vec<f32>, Vec<Vec<f32>>) {
    let rows = dims.rows();
    let tr = task_rows(dims.nodes);
    let mut g_x = buffers::zeroed(rows * w.e);
    let parts = x
        .par_chunks(tr * w.e)
        .zip(saved.0.par_chunks(tr * 3 * w.e))
        .zip(saved.1.par_chunks(tr * w.e))
        .zip(g_out.par_chunks(tr * w.e_out))
        .zip(g_x.par_chunks_mut(tr * w.e))
        .enumerate()
        .map(|(t, ((((x, qkv), ctx), g_out), g_x))| {
            let mut g = vec![
                vec![0f32; 3 * w.e * w.e],
                vec![0f32; 3 * w.e],
                vec![0f32; w.e * w.e_out],
                vec![0f32; w.e_out],
            ];
            let [in_w, in_b, out_w, out_b] = g.as_mut_slice() else {
                unreachable!("four buffers")
            };
            let graphs = Graphs {
                nodes: dims.nodes,
                mask: mask.map(|m| (m, t * GRAPHS_PER_TASK)),
            };
            let grads = AttentionGrads {
                x: Some(g_x),
                in_w,
                in_b,
                out_w,
                out_b,
            };
            attention::backward(x, qkv, ctx, w, graphs, g_out, grads);
            g
        })
        .collect();
    (g_x, sum_grads_in_order(parts))
}

/// Graphs per forward pass in inference: with the running statistics every graph is
/// encoded on its own, so the batch is cut into pieces whose activations stay in cache
/// (and are small enough for the allocator to reuse instead of mapping fresh pages).
const INFERENCE_GRAPHS: usize = 2 * GRAPHS_PER_TASK;

/// The graph vectors (`[graphs, d]`) of the encoder in inference: batch norms on their
/// running statistics, no dropout, pieces of [`INFERENCE_GRAPHS`] graphs in parallel.
///
/// # Errors
/// As [`forward`].
pub(crate) fn infer(
    plan: &Plan,
    params: &[f32],
    input: &HostInput,
    running: &[RunningStats],
) -> Result<Vec<f32>> {
    let graphs = input.dims.graphs;
    let pieces = (0..graphs.div_ceil(INFERENCE_GRAPHS))
        .into_par_iter()
        .map(|p| {
            let range = p * INFERENCE_GRAPHS..((p + 1) * INFERENCE_GRAPHS).min(graphs);
            let piece = input.graphs(range);
            Ok(forward(plan, params, &piece, &Stats::Running(running), None)?.vectors)
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(pieces.concat())
}

/// The forward pass of the encoder.
///
/// # Errors
/// [`Error::Input`] when an input the encoder reads is missing or has another width than
/// its branch expects.
pub(crate) fn forward(
    plan: &Plan,
    params: &[f32],
    input: &HostInput,
    stats: &Stats<'_>,
    dropout: Option<Dropout>,
) -> Result<Forward> {
    let dims = input.dims;
    let rows = dims.rows();
    let mut batch_stats = vec![None; plan.norms];
    let mut outputs = Vec::with_capacity(plan.branches.len());
    let mut layer_tapes = Vec::with_capacity(plan.branches.len());
    for branch in &plan.branches {
        let (x, channels) = input.get(branch.input).ok_or_else(|| {
            Error::Input(format!("the encoder needs the {:?} input", branch.input))
        })?;
        let first = branch.layers.first().map_or(*channels, |l| l.d_in);
        if *channels != first || x.len() != rows * channels {
            return Err(Error::Input(format!(
                "{:?} input of {channels} channels for a branch of {first}",
                branch.input
            )));
        }
        let mut outs = vec![buffers::copied(x)];
        let mut tapes = Vec::with_capacity(branch.layers.len());
        for (l, layer) in branch.layers.iter().enumerate() {
            let mask = dropout.map(|d| {
                d.mask(Site::Layer {
                    branch: branch.site,
                    layer: l,
                })
            });
            let h = outs.last().map_or(&[][..], Vec::as_slice);
            let (out, tape) = layers::forward(h, dims, branch, layer, params, stats, mask.as_ref());
            if matches!(stats, Stats::Batch) {
                batch_stats[layer.norm.index] = Some(RunningStats {
                    mean: tape.map.mean.clone(),
                    var: tape.map.var.clone(),
                });
            }
            outs.push(out);
            tapes.push(tape);
        }
        outputs.push(outs);
        layer_tapes.push(tapes);
    }
    // The branches' outputs side by side.
    let widths: Vec<usize> = plan
        .branches
        .iter()
        .map(|b| b.layers.last().map_or(0, |l| l.d_out))
        .collect();
    let total: usize = widths.iter().sum();
    let mut fused_input = buffers::to_overwrite(rows * total);
    for (r, row) in fused_input.chunks_exact_mut(total.max(1)).enumerate() {
        let mut at = 0;
        for (outs, &w) in outputs.iter().zip(&widths) {
            let last = outs.last().map_or(&[][..], Vec::as_slice);
            row[at..at + w].copy_from_slice(&last[r * w..(r + 1) * w]);
            at += w;
        }
    }
    let d = plan.d_model;
    let mut nodes = buffers::to_overwrite(rows * d);
    let fusion = match plan.fusion {
        FusionPlan::Attention { attention, window } => {
            let (out_w, out_b) = folded(&attention, window, params);
            let w = weights_of(&attention, params, (&out_w, &out_b), d);
            let mask = dropout.map(|dr| dr.mask(Site::FusionAttention));
            let (qkv, ctx) = attention_forward(&fused_input, dims, w, mask.as_ref(), &mut nodes);
            FusionTape::Attention { qkv, ctx }
        }
        FusionPlan::Conv {
            weight, d_in, norm, ..
        } => {
            let mut z = buffers::to_overwrite(rows * d);
            let tr = task_rows(dims.nodes);
            fused_input
                .par_chunks(tr * d_in)
                .zip(z.par_chunks_mut(tr * d))
                .for_each(|(x, z)| {
                    let n = x.len() / d_in;
                    matmul(
                        z,
                        Operand::new(x, n, d_in),
                        Operand::transposed(weight.of(params), d_in, d),
                        false,
                    );
                });
            let map = norm_map(stats, &norm, params, || batch_moments(&z, d, tr));
            z.par_chunks(tr * d)
                .zip(nodes.par_chunks_mut(tr * d))
                .for_each(|(z, o)| normalise(z, &map, SLOPE_F32, None, o));
            if matches!(stats, Stats::Batch) {
                batch_stats[norm.index] = Some(RunningStats {
                    mean: map.mean.clone(),
                    var: map.var.clone(),
                });
            }
            FusionTape::Conv { z, map }
        }
    };
    let (vectors, pooling) = pooling_forward(plan, params, dims, &nodes, dropout);
    Ok(Forward {
        vectors,
        batch_stats: batch_stats.into_iter().flatten().collect(),
        tape: Tape {
            dims,
            dropout,
            outputs,
            layers: layer_tapes,
            fused_input,
            fusion,
            nodes,
            pooling,
        },
    })
}

/// The graph embedding of the node embeddings `f` (`[rows, d]`).
fn pooling_forward(
    plan: &Plan,
    params: &[f32],
    dims: Dims,
    f: &[f32],
    dropout: Option<Dropout>,
) -> (Vec<f32>, PoolingTape) {
    let (n, d) = (dims.nodes, plan.d_model);
    let mut vectors = vec![0f32; dims.graphs * d];
    let mut contexts = vec![0f32; dims.graphs * d];
    let mut means = Vec::new();
    let mut weights = vec![0f32; dims.rows()];
    let attention = match plan.pooling {
        PoolingPlan::Attention(att) => {
            let mut g = buffers::zeroed(dims.rows() * d);
            let w = weights_of(
                &att,
                params,
                (att.out_w.of(params), att.out_b.of(params)),
                d,
            );
            let mask = dropout.map(|dr| dr.mask(Site::PoolingAttention));
            let saved = attention_forward(f, dims, w, mask.as_ref(), &mut g);
            for (b, ((gb, cb), fb)) in g
                .chunks_exact(n * d)
                .zip(contexts.chunks_exact_mut(d))
                .zip(f.chunks_exact(n * d))
                .enumerate()
            {
                cb.copy_from_slice(&context(&node_mean(gb, d)));
                pool(
                    fb,
                    cb,
                    &mut weights[b * n..(b + 1) * n],
                    &mut vectors[b * d..(b + 1) * d],
                );
            }
            buffers::recycle(g);
            Some(saved)
        }
        PoolingPlan::SimGnn { weight } => {
            means = vec![0f32; dims.graphs * d];
            let w = weight.of(params);
            for (b, ((mb, cb), fb)) in means
                .chunks_exact_mut(d)
                .zip(contexts.chunks_exact_mut(d))
                .zip(f.chunks_exact(n * d))
                .enumerate()
            {
                mb.copy_from_slice(&node_mean(fb, d));
                let mut t = vec![0f32; d];
                matmul(&mut t, Operand::new(mb, 1, d), Operand::new(w, d, d), false);
                cb.copy_from_slice(&context(&t));
                pool(
                    fb,
                    cb,
                    &mut weights[b * n..(b + 1) * n],
                    &mut vectors[b * d..(b + 1) * d],
                );
            }
            None
        }
    };
    (
        vectors,
        PoolingTape {
            attention,
            means,
            contexts,
            weights,
        },
    )
}

/// The backward pass of the encoder from the gradient at the graph vectors: the gradient of
/// every parameter, in the flat layout.
pub(crate) fn backward(plan: &Plan, params: &[f32], tape: &Tape, g_vectors: &[f32]) -> Vec<f32> {
    let mut grads = vec![0f32; plan.len];
    let g_f = pooling_backward(plan, params, tape, g_vectors, &mut grads);
    let g_fused = fusion_backward(plan, params, tape, &g_f, &mut grads);
    buffers::recycle(g_f);
    branches_backward(plan, params, tape, &g_fused, &mut grads);
    buffers::recycle(g_fused);
    grads
}

/// The graph embedding's backward pass: the gradient at the fused node features (`[rows, d]`)
/// from the gradient at the graph vectors, the pooling's parameter gradients added to `grads`.
fn pooling_backward(
    plan: &Plan,
    params: &[f32],
    tape: &Tape,
    g_vectors: &[f32],
    grads: &mut [f32],
) -> Vec<f32> {
    let dims = tape.dims;
    let (rows, n, d) = (dims.rows(), dims.nodes, plan.d_model);
    let f = &tape.nodes;
    let p = &tape.pooling;
    let mut g_f = buffers::zeroed(rows * d);
    let mut g_m = vec![0f32; dims.graphs * d];
    for (b, (g_fb, g_mb)) in g_f
        .chunks_exact_mut(n * d)
        .zip(g_m.chunks_exact_mut(d))
        .enumerate()
    {
        let (fb, cb) = (
            &f[b * n * d..(b + 1) * n * d],
            &p.contexts[b * d..(b + 1) * d],
        );
        let g = pool_backward(
            fb,
            cb,
            &p.weights[b * n..(b + 1) * n],
            &g_vectors[b * d..(b + 1) * d],
            g_fb,
        );
        g_mb.copy_from_slice(&g);
    }
    match plan.pooling {
        PoolingPlan::Attention(att) => {
            // The context's argument is the mean of the attention's output.
            let g_g: Vec<f32> = (0..rows * d)
                .map(|i| g_m[(i / (n * d)) * d + i % d] / n as f32)
                .collect();
            let w = weights_of(
                &att,
                params,
                (att.out_w.of(params), att.out_b.of(params)),
                d,
            );
            let mask = tape.dropout.map(|dr| dr.mask(Site::PoolingAttention));
            let saved = p
                .attention
                .as_ref()
                .map(|(q, c)| (q.as_slice(), c.as_slice()))
                .unwrap_or((&[], &[]));
            let (g_x, g) = attention_backward(f, saved, dims, w, mask.as_ref(), &g_g);
            add_attention_grads(&att, &g, grads);
            att.out_w.add(grads, &g[2]);
            att.out_b.add(grads, &g[3]);
            for (a, b) in g_f.iter_mut().zip(&g_x) {
                *a += b;
            }
            buffers::recycle(g_x);
        }
        PoolingPlan::SimGnn { weight } => {
            let w = weight.of(params);
            let mut g_w = vec![0f32; d * d];
            for (b, g_fb) in g_f.chunks_exact_mut(n * d).enumerate() {
                let (mb, g_t) = (&p.means[b * d..(b + 1) * d], &g_m[b * d..(b + 1) * d]);
                matmul(
                    &mut g_w,
                    Operand::transposed(mb, d, 1),
                    Operand::new(g_t, 1, d),
                    true,
                );
                let mut g_mean = vec![0f32; d];
                matmul(
                    &mut g_mean,
                    Operand::new(g_t, 1, d),
                    Operand::transposed(w, d, d),
                    false,
                );
                for row in g_fb.chunks_exact_mut(d) {
                    for (a, g) in row.iter_mut().zip(&g_mean) {
                        *a += g / n as f32;
                    }
                }
            }
            weight.add(grads, &g_w);
        }
    }
    g_f
}

/// The fusion's backward pass: the gradient at the branches' concatenated outputs from the
/// gradient at the fused node features `g_f`, the fusion's parameter gradients added to
/// `grads`.
fn fusion_backward(
    plan: &Plan,
    params: &[f32],
    tape: &Tape,
    g_f: &[f32],
    grads: &mut [f32],
) -> Vec<f32> {
    let dims = tape.dims;
    let (rows, n, d) = (dims.rows(), dims.nodes, plan.d_model);
    match (plan.fusion, &tape.fusion) {
        (FusionPlan::Attention { attention, window }, FusionTape::Attention { qkv, ctx }) => {
            let (out_w, out_b) = folded(&attention, window, params);
            let w = weights_of(&attention, params, (&out_w, &out_b), d);
            let mask = tape.dropout.map(|dr| dr.mask(Site::FusionAttention));
            let (g_x, g) =
                attention_backward(&tape.fused_input, (qkv, ctx), dims, w, mask.as_ref(), g_f);
            add_attention_grads(&attention, &g, grads);
            add_unfolded(&attention, window, &g[2], &g[3], grads);
            g_x
        }
        (
            FusionPlan::Conv {
                weight, d_in, norm, ..
            },
            FusionTape::Conv { z, map },
        ) => {
            let tr = task_rows(n);
            let (g_beta, g_gamma) = row_grad_sums(z, g_f, map, SLOPE_F32, None, tr);
            add_norm_grads(&norm, &g_beta, &g_gamma, grads);
            let grad = NormGrad::new(map, norm.gamma.of(params), &g_beta, &g_gamma, rows);
            let w = weight.of(params);
            let mut g_x = buffers::zeroed(rows * d_in);
            let parts = z
                .par_chunks(tr * d)
                .zip(g_f.par_chunks(tr * d))
                .zip(tape.fused_input.par_chunks(tr * d_in))
                .zip(g_x.par_chunks_mut(tr * d_in))
                .map(|(((z, g), x), g_x)| {
                    let m = z.len() / d;
                    let mut g_z = vec![0f32; z.len()];
                    row_input_grad(z, g, map, &grad, SLOPE_F32, None, &mut g_z);
                    matmul(
                        g_x,
                        Operand::new(&g_z, m, d),
                        Operand::new(w, d, d_in),
                        false,
                    );
                    let mut g_w = vec![0f32; d * d_in];
                    matmul(
                        &mut g_w,
                        Operand::transposed(&g_z, d, m),
                        Operand::new(x, m, d_in),
                        false,
                    );
                    vec![g_w]
                })
                .collect();
            if let Some(g_w) = sum_grads_in_order(parts).first() {
                weight.add(grads, g_w);
            }
            g_x
        }
        _ => unreachable!("the tape was made by this plan"),
    }
}

/// The branches' backward passes, last layer first, from the gradient at their concatenated
/// outputs `g_fused`, their parameter gradients added to `grads`.
fn branches_backward(plan: &Plan, params: &[f32], tape: &Tape, g_fused: &[f32], grads: &mut [f32]) {
    let dims = tape.dims;
    let rows = dims.rows();
    let total = tape.fused_input.len() / rows.max(1);
    let mut at = 0;
    for (b, branch) in plan.branches.iter().enumerate() {
        let w = branch.layers.last().map_or(0, |l| l.d_out);
        let mut g = buffers::zeroed(rows * w);
        for (row, out) in g_fused
            .chunks_exact(total.max(1))
            .zip(g.chunks_exact_mut(w.max(1)))
        {
            out.copy_from_slice(&row[at..at + w]);
        }
        at += w;
        for (l, layer) in branch.layers.iter().enumerate().rev() {
            let mask = tape.dropout.map(|dr| {
                dr.mask(Site::Layer {
                    branch: branch.site,
                    layer: l,
                })
            });
            let h = &tape.outputs[b][l];
            let g_h = layers::backward(
                h,
                dims,
                branch,
                layer,
                params,
                &tape.layers[b][l],
                &g,
                mask.as_ref(),
                l > 0,
                grads,
            );
            match g_h {
                Some(g_h) => buffers::recycle(std::mem::replace(&mut g, g_h)),
                None => break,
            }
        }
        buffers::recycle(g);
    }
}

/// Adds the input projection's gradients (`g[0]`, `g[1]`) of a self-attention.
fn add_attention_grads(att: &AttentionPlan, g: &[Vec<f32>], grads: &mut [f32]) {
    let slots: [Slot; 2] = [att.in_w, att.in_b];
    for (slot, g) in slots.iter().zip(g) {
        slot.add(grads, g);
    }
}
