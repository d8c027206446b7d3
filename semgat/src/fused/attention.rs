//! Multi-head self-attention (torch's `nn.MultiheadAttention`, packed input projection),
//! forward and backward, one chunk of graphs at a time (see [`crate::SelfAttention`]).
//!
//! Per graph and head: `A = softmax(Q K^T / sqrt(d))` over the keys, dropout on `A`, context
//! `A V`; then the output projection. The weights `A` are recomputed in the backward pass
//! instead of kept.

use super::gemm::{Operand, add_bias, add_column_sums, matmul};
use crate::dropout::Mask;
use crate::host::{dispatch_wide, softmax_columns};

/// The parameters of a self-attention.
#[derive(Clone, Copy, Debug)]
pub(crate) struct AttentionWeights<'a> {
    /// `[3E, E]`: query, key and value projections (torch layout).
    pub in_w: &'a [f32],
    /// `[3E]`.
    pub in_b: &'a [f32],
    /// `[E, E_out]`: the output projection (burn layout).
    pub out_w: &'a [f32],
    /// `[E_out]`.
    pub out_b: &'a [f32],
    /// Model width E.
    pub e: usize,
    /// Output width.
    pub e_out: usize,
    /// Heads.
    pub heads: usize,
}

/// A chunk's place in the batch: nodes per graph and, for the dropout mask, its first graph.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Graphs<'a> {
    /// Nodes per graph.
    pub nodes: usize,
    /// The mask of the attention weights, and the chunk's first graph in the batch.
    pub mask: Option<(&'a Mask, usize)>,
}

/// What the forward pass of a chunk keeps.
pub(crate) struct AttentionSaved<'a> {
    /// `[rows, 3E]`: queries, keys, values.
    pub qkv: &'a mut [f32],
    /// `[rows, E]`: the context before the output projection.
    pub ctx: &'a mut [f32],
}

/// The forward pass of a chunk: `x` (`[rows, E]`) to `out` (`[rows, E_out]`).
pub(crate) fn forward(
    x: &[f32],
    w: AttentionWeights<'_>,
    graphs: Graphs<'_>,
    saved: AttentionSaved<'_>,
    out: &mut [f32],
) {
    let rows = x.len() / w.e;
    matmul(
        saved.qkv,
        Operand::new(x, rows, w.e),
        Operand::transposed(w.in_w, w.e, 3 * w.e),
        false,
    );
    add_bias(saved.qkv, w.in_b);
    let n = graphs.nodes;
    let mut scratch = Scratch::new(n, w.e / w.heads);
    for (g, (qkv, ctx)) in saved
        .qkv
        .chunks_exact(n * 3 * w.e)
        .zip(saved.ctx.chunks_exact_mut(n * w.e))
        .enumerate()
    {
        for h in 0..w.heads {
            let mask = graphs
                .mask
                .map(|(m, first)| (m, ((first + g) * w.heads + h) * n * n));
            head_forward(qkv, w.e, w.heads, h, n, mask, &mut scratch, ctx);
        }
    }
    matmul(
        out,
        Operand::new(saved.ctx, rows, w.e),
        Operand::new(w.out_w, w.e, w.e_out),
        false,
    );
    add_bias(out, w.out_b);
}

/// Per-head buffers, node-minor so that the inner loops run over the query nodes `i`.
struct Scratch {
    /// `[dh, n]`: the head's queries, scaled by `1 / sqrt(dh)`.
    queries_t: Vec<f32>,
    /// `[n (key j), n (query i)]`: the softmax weights `A^T`.
    weights_t: Vec<f32>,
    /// `[n, n]`: the weights after dropout.
    dropped_t: Vec<f32>,
    /// `[dh, n]`: the head's context, or its gradient.
    context_t: Vec<f32>,
    /// `[n, n]`: a gradient at the weights.
    grad_t: Vec<f32>,
    /// `[dh, n]`: the gradient at the queries.
    grad_q_t: Vec<f32>,
    max: Vec<f32>,
    sum: Vec<f32>,
}

impl Scratch {
    fn new(n: usize, dh: usize) -> Self {
        Scratch {
            queries_t: vec![0f32; dh * n],
            weights_t: vec![0f32; n * n],
            dropped_t: vec![0f32; n * n],
            context_t: vec![0f32; dh * n],
            grad_t: vec![0f32; n * n],
            grad_q_t: vec![0f32; dh * n],
            max: vec![0f32; n],
            sum: vec![0f32; n],
        }
    }
}

/// The softmax weights of head `h` of one graph (`qkv` `[n, 3E]`) into `scratch`, and the
/// weights after dropout (element `(i, j)` is mask element `first + i n + j`).
#[inline(always)]
fn weights(
    qkv: &[f32],
    e: usize,
    heads: usize,
    h: usize,
    n: usize,
    mask: Option<(&Mask, usize)>,
    s: &mut Scratch,
) {
    let dh = e / heads;
    let scale = 1.0 / (dh as f32).sqrt();
    for (i, row) in qkv.chunks_exact(3 * e).enumerate() {
        for d in 0..dh {
            s.queries_t[d * n + i] = row[h * dh + d] * scale;
        }
    }
    // weights_t[j][i] = q_i . k_j / sqrt(dh)
    for (j, row) in qkv.chunks_exact(3 * e).enumerate() {
        let key = &row[e + h * dh..e + (h + 1) * dh];
        let st = &mut s.weights_t[j * n..(j + 1) * n];
        st.fill(0.0);
        for (d, &kd) in key.iter().enumerate() {
            for (v, &q) in st.iter_mut().zip(&s.queries_t[d * n..(d + 1) * n]) {
                *v += q * kd;
            }
        }
    }
    softmax_columns(&mut s.weights_t, n, n, &mut s.max, &mut s.sum);
    s.dropped_t.copy_from_slice(&s.weights_t);
    if let Some((mask, first)) = mask {
        for j in 0..n {
            for i in 0..n {
                s.dropped_t[j * n + i] *= mask.value(first + i * n + j);
            }
        }
    }
}

dispatch_wide! {
    /// Head `h` of one graph: its context into `ctx` (`[n, E]`).
    #[allow(clippy::too_many_arguments)]
    fn head_forward(
        qkv: &[f32],
        e: usize,
        heads: usize,
        h: usize,
        n: usize,
        mask: Option<(&Mask, usize)>,
        s: &mut Scratch,
        ctx: &mut [f32],
    ) -> () => head_forward_body
}

#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn head_forward_body(
    qkv: &[f32],
    e: usize,
    heads: usize,
    h: usize,
    n: usize,
    mask: Option<(&Mask, usize)>,
    s: &mut Scratch,
    ctx: &mut [f32],
) {
    let dh = e / heads;
    weights(qkv, e, heads, h, n, mask, s);
    // context_t[d][i] = sum_j v_j[d] A'[i][j]
    s.context_t.fill(0.0);
    for (j, row) in qkv.chunks_exact(3 * e).enumerate() {
        let value = &row[2 * e + h * dh..2 * e + (h + 1) * dh];
        let wt = &s.dropped_t[j * n..(j + 1) * n];
        for (d, &vd) in value.iter().enumerate() {
            for (c, &a) in s.context_t[d * n..(d + 1) * n].iter_mut().zip(wt) {
                *c += a * vd;
            }
        }
    }
    for (i, row) in ctx.chunks_exact_mut(e).enumerate() {
        for d in 0..dh {
            row[h * dh + d] = s.context_t[d * n + i];
        }
    }
}

/// The gradients of a self-attention's parameters (added to) and input.
pub(crate) struct AttentionGrads<'a> {
    /// `[rows, E]`: the input gradient, when wanted.
    pub x: Option<&'a mut [f32]>,
    /// `[3E, E]`.
    pub in_w: &'a mut [f32],
    /// `[3E]`.
    pub in_b: &'a mut [f32],
    /// `[E, E_out]`.
    pub out_w: &'a mut [f32],
    /// `[E_out]`.
    pub out_b: &'a mut [f32],
}

/// The backward pass of a chunk from `g_out` (`[rows, E_out]`).
pub(crate) fn backward(
    x: &[f32],
    qkv: &[f32],
    ctx: &[f32],
    w: AttentionWeights<'_>,
    graphs: Graphs<'_>,
    g_out: &[f32],
    grads: AttentionGrads<'_>,
) {
    let rows = x.len() / w.e;
    let n = graphs.nodes;
    let mut g_ctx = vec![0f32; rows * w.e];
    matmul(
        &mut g_ctx,
        Operand::new(g_out, rows, w.e_out),
        Operand::transposed(w.out_w, w.e_out, w.e),
        false,
    );
    matmul(
        grads.out_w,
        Operand::transposed(ctx, w.e, rows),
        Operand::new(g_out, rows, w.e_out),
        true,
    );
    add_column_sums(grads.out_b, g_out);
    let mut g_qkv = vec![0f32; rows * 3 * w.e];
    let mut scratch = Scratch::new(n, w.e / w.heads);
    for (g, ((qkv, g_ctx), g_qkv)) in qkv
        .chunks_exact(n * 3 * w.e)
        .zip(g_ctx.chunks_exact(n * w.e))
        .zip(g_qkv.chunks_exact_mut(n * 3 * w.e))
        .enumerate()
    {
        for h in 0..w.heads {
            let mask = graphs
                .mask
                .map(|(m, first)| (m, ((first + g) * w.heads + h) * n * n));
            head_backward(qkv, g_ctx, w.e, w.heads, h, n, mask, &mut scratch, g_qkv);
        }
    }
    if let Some(g_x) = grads.x {
        matmul(
            g_x,
            Operand::new(&g_qkv, rows, 3 * w.e),
            Operand::new(w.in_w, 3 * w.e, w.e),
            false,
        );
    }
    matmul(
        grads.in_w,
        Operand::transposed(&g_qkv, 3 * w.e, rows),
        Operand::new(x, rows, w.e),
        true,
    );
    add_column_sums(grads.in_b, &g_qkv);
}

dispatch_wide! {
    /// The gradient at head `h`'s queries, keys and values of one graph, from the gradient at
    /// its context (`g_ctx` `[n, E]`), into `g_qkv` (`[n, 3E]`).
    #[allow(clippy::too_many_arguments)]
    fn head_backward(
        qkv: &[f32],
        g_ctx: &[f32],
        e: usize,
        heads: usize,
        h: usize,
        n: usize,
        mask: Option<(&Mask, usize)>,
        s: &mut Scratch,
        g_qkv: &mut [f32],
    ) -> () => head_backward_body
}

#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn head_backward_body(
    qkv: &[f32],
    g_ctx: &[f32],
    e: usize,
    heads: usize,
    h: usize,
    n: usize,
    mask: Option<(&Mask, usize)>,
    s: &mut Scratch,
    g_qkv: &mut [f32],
) {
    let dh = e / heads;
    let scale = 1.0 / (dh as f32).sqrt();
    weights(qkv, e, heads, h, n, mask, s);
    // The context gradient, node-minor.
    for (i, row) in g_ctx.chunks_exact(e).enumerate() {
        for d in 0..dh {
            s.context_t[d * n + i] = row[h * dh + d];
        }
    }
    // grad_t[j][i] = dL/dA'[i][j] = v_j . g_ctx_i; g_v_j[d] = sum_i A'[i][j] g_ctx_i[d].
    for (j, row) in qkv.chunks_exact(3 * e).enumerate() {
        let value = &row[2 * e + h * dh..2 * e + (h + 1) * dh];
        let gt = &mut s.grad_t[j * n..(j + 1) * n];
        gt.fill(0.0);
        for (d, &vd) in value.iter().enumerate() {
            for (g, &c) in gt.iter_mut().zip(&s.context_t[d * n..(d + 1) * n]) {
                *g += vd * c;
            }
        }
        let wt = &s.dropped_t[j * n..(j + 1) * n];
        let g_value = &mut g_qkv[j * 3 * e + 2 * e + h * dh..j * 3 * e + 2 * e + (h + 1) * dh];
        for (d, gv) in g_value.iter_mut().enumerate() {
            *gv = wt
                .iter()
                .zip(&s.context_t[d * n..(d + 1) * n])
                .map(|(a, c)| a * c)
                .sum();
        }
    }
    // Through the dropout, then the softmax over the keys of each query.
    if let Some((mask, first)) = mask {
        for j in 0..n {
            for i in 0..n {
                s.grad_t[j * n + i] *= mask.value(first + i * n + j);
            }
        }
    }
    let dot = &mut s.sum;
    dot.fill(0.0);
    for (wt, gt) in s.weights_t.chunks_exact(n).zip(s.grad_t.chunks_exact(n)) {
        for ((d, &a), &g) in dot.iter_mut().zip(wt).zip(gt) {
            *d += a * g;
        }
    }
    for (wt, gt) in s
        .weights_t
        .chunks_exact(n)
        .zip(s.grad_t.chunks_exact_mut(n))
    {
        for ((g, &a), &d) in gt.iter_mut().zip(wt).zip(dot.iter()) {
            *g = a * (*g - d);
        }
    }
    // grad_t now holds dL/dS^T; S = q k^T / sqrt(dh).
    s.grad_q_t.fill(0.0);
    for (j, row) in qkv.chunks_exact(3 * e).enumerate() {
        let key = &row[e + h * dh..e + (h + 1) * dh];
        let gt = &s.grad_t[j * n..(j + 1) * n];
        for (d, &kd) in key.iter().enumerate() {
            for (g, &gs) in s.grad_q_t[d * n..(d + 1) * n].iter_mut().zip(gt) {
                *g += gs * kd * scale;
            }
        }
        let g_key = &mut g_qkv[j * 3 * e + e + h * dh..j * 3 * e + e + (h + 1) * dh];
        for (d, gk) in g_key.iter_mut().enumerate() {
            *gk = gt
                .iter()
                .zip(&s.queries_t[d * n..(d + 1) * n])
                .map(|(g, q)| g * q)
                .sum();
        }
    }
    for (i, row) in g_qkv.chunks_exact_mut(3 * e).enumerate() {
        for d in 0..dh {
            row[h * dh + d] = s.grad_q_t[d * n + i];
        }
    }
}
