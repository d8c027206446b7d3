//! Multi-head self-attention (torch's `nn.MultiheadAttention`, packed input projection),
//! forward and backward, one chunk of graphs at a time (see [`crate::SelfAttention`]).
//!
//! Per graph and head: `A = softmax(Q K^T / sqrt(d))` over the keys, dropout on `A`, context
//! `A V`; then the output projection. The weights `A` are recomputed in the backward pass
//! instead of kept.

use super::activation::softmax_columns;
use super::gemm::{Operand, add_bias, add_column_sums, matmul, matmul_strided};
use crate::dropout::Mask;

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
    let mut scratch = Scratch::new(n);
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
            head_forward(qkv, w.e, w.heads, h, mask, &mut scratch, ctx);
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

/// Per-head buffers: `[n (key j), n (query i)]` matrices, so that the softmax runs over the
/// rows with the queries in the vector lanes.
struct Scratch {
    /// The softmax weights `A^T`.
    weights_t: Vec<f32>,
    /// The weights after dropout (filled only when there is a mask).
    dropped_t: Vec<f32>,
    /// A gradient at the weights.
    grad_t: Vec<f32>,
    /// Per query: a sum of the softmax's backward pass.
    sum: Vec<f32>,
}

impl Scratch {
    /// The weights after dropout: [`Scratch::dropped_t`], or the weights without a mask.
    fn dropped(&self, mask: Option<(&Mask, usize)>) -> &[f32] {
        if mask.is_some() {
            &self.dropped_t
        } else {
            &self.weights_t
        }
    }

    fn new(n: usize) -> Self {
        Scratch {
            weights_t: vec![0f32; n * n],
            dropped_t: vec![0f32; n * n],
            grad_t: vec![0f32; n * n],
            sum: vec![0f32; n],
        }
    }
}

/// Head `h`'s queries, keys or values (`part` 0, 1, 2) of one graph (`qkv` `[n, 3E]`) as an
/// `[n, dh]` operand, or transposed.
fn part<'a>(
    qkv: &'a [f32],
    e: usize,
    dh: usize,
    h: usize,
    part: usize,
    transposed: bool,
) -> Operand<'a> {
    let n = qkv.len() / (3 * e);
    let data = &qkv[part * e + h * dh..];
    if transposed {
        Operand::strided(data, (dh, n), 1, 3 * e)
    } else {
        Operand::strided(data, (n, dh), 3 * e, 1)
    }
}

/// Multiplies a `[j][i]` matrix by the mask of the `[i][j]` weights.
fn apply_mask_t(values_t: &mut [f32], n: usize, mask: &Mask, first: usize) {
    for (j, row) in values_t.chunks_exact_mut(n).enumerate() {
        for (i, v) in row.iter_mut().enumerate() {
            *v *= mask.value(first + i * n + j);
        }
    }
}

/// Head `h` of one graph: its context into `ctx` (`[n, E]`).
fn head_forward(
    qkv: &[f32],
    e: usize,
    heads: usize,
    h: usize,
    mask: Option<(&Mask, usize)>,
    s: &mut Scratch,
    ctx: &mut [f32],
) {
    let dh = e / heads;
    let n = qkv.len() / (3 * e);
    head_weights(qkv, e, heads, h, mask, s);
    // ctx[i][h dh + d] = sum_j A'[i][j] v_j[d]
    matmul_strided(
        &mut ctx[h * dh..],
        e,
        Operand::transposed(s.dropped(mask), n, n),
        part(qkv, e, dh, h, 2, false),
        1.0,
        false,
    );
}

crate::simd::dispatch_wide! {
    /// The softmax weights of head `h` of one graph into `scratch`, and the weights after dropout
    /// (element `(i, j)` is mask element `first + i n + j`).
    fn head_weights(
        qkv: &[f32],
        e: usize,
        heads: usize,
        h: usize,
        mask: Option<(&Mask, usize)>,
        s: &mut Scratch,
    ) {
        let dh = e / heads;
        let n = qkv.len() / (3 * e);
        let scale = 1.0 / (dh as f32).sqrt();
        // weights_t[j][i] = k_j . q_i / sqrt(dh)
        matmul_strided(
            &mut s.weights_t,
            n,
            part(qkv, e, dh, h, 1, false),
            part(qkv, e, dh, h, 0, true),
            scale,
            false,
        );
        softmax_columns(&mut s.weights_t, n, n);
        if let Some((mask, first)) = mask {
            s.dropped_t.copy_from_slice(&s.weights_t);
            apply_mask_t(&mut s.dropped_t, n, mask, first);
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
    let mut scratch = Scratch::new(n);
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
            head_backward(qkv, g_ctx, w.e, w.heads, h, mask, &mut scratch, g_qkv);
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

/// The gradient at head `h`'s queries, keys and values of one graph, from the gradient at its
/// context (`g_ctx` `[n, E]`), into `g_qkv` (`[n, 3E]`).
#[allow(clippy::too_many_arguments)]
fn head_backward(
    qkv: &[f32],
    g_ctx: &[f32],
    e: usize,
    heads: usize,
    h: usize,
    mask: Option<(&Mask, usize)>,
    s: &mut Scratch,
    g_qkv: &mut [f32],
) {
    let dh = e / heads;
    let n = qkv.len() / (3 * e);
    let scale = 1.0 / (dh as f32).sqrt();
    head_weights(qkv, e, heads, h, mask, s);
    let g_ctx_h = |transposed: bool| {
        if transposed {
            Operand::strided(&g_ctx[h * dh..], (dh, n), 1, e)
        } else {
            Operand::strided(&g_ctx[h * dh..], (n, dh), e, 1)
        }
    };
    // grad_t[j][i] = dL/dA'[i][j] = v_j . g_ctx_i
    matmul_strided(
        &mut s.grad_t,
        n,
        part(qkv, e, dh, h, 2, false),
        g_ctx_h(true),
        1.0,
        false,
    );
    // g_v_j = sum_i A'[i][j] g_ctx_i
    matmul_strided(
        &mut g_qkv[2 * e + h * dh..],
        3 * e,
        Operand::new(s.dropped(mask), n, n),
        g_ctx_h(false),
        1.0,
        false,
    );
    if let Some((mask, first)) = mask {
        apply_mask_t(&mut s.grad_t, n, mask, first);
    }
    softmax_backward_t(&s.weights_t, n, &mut s.sum, &mut s.grad_t);
    // grad_t now holds dL/dS^T, with S = q k^T / sqrt(dh).
    matmul_strided(
        &mut g_qkv[h * dh..],
        3 * e,
        Operand::transposed(&s.grad_t, n, n),
        part(qkv, e, dh, h, 1, false),
        scale,
        false,
    );
    matmul_strided(
        &mut g_qkv[e + h * dh..],
        3 * e,
        Operand::new(&s.grad_t, n, n),
        part(qkv, e, dh, h, 0, false),
        scale,
        false,
    );
}

crate::simd::dispatch_wide! {
    /// The softmax's backward pass over the keys of each query, on `[j][i]` matrices:
    /// `g <- A (g - sum_j A g)` per query `i`.
    fn softmax_backward_t(weights_t: &[f32], n: usize, dot: &mut [f32], grad_t: &mut [f32]) {
        dot.fill(0.0);
        for (wt, gt) in weights_t.chunks_exact(n).zip(grad_t.chunks_exact(n)) {
            for ((d, &a), &g) in dot.iter_mut().zip(wt).zip(gt) {
                *d += a * g;
            }
        }
        for (wt, gt) in weights_t.chunks_exact(n).zip(grad_t.chunks_exact_mut(n)) {
            for ((g, &a), &d) in gt.iter_mut().zip(wt).zip(dot.iter()) {
                *g = a * (*g - d);
            }
        }
    }
}
