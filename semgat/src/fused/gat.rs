//! The GAT layer's attention over the kNN edges, forward and backward, one chunk of graphs at
//! a time (see [`crate::GatConv`] for the function).
//!
//! Per node `i` with projections `P = h W_c`, `Q = h W_n` (`[rows, F']`) and scores
//! `sp_i = P_i a`, `sq_j = Q_j a` per head: `alpha_ij = softmax_j(LeakyReLU(sp_i + sq_j))`,
//! output `LeakyReLU(P_i + sum_j alpha_ij Q_j)`. Inside the kernels `P` and `Q` are kept in
//! head-minor channel order (channel `t` of head `z` at `t H + z`, the layout of `a`), so
//! that every loop runs over the heads with one weight per head and no sum runs across a
//! vector; the layer's output is written in its own order (`z c + t`).

use super::gemm::{Operand, matmul};
use crate::host::{dispatch_wide, lrelu, softmax_columns};

/// The sizes of a GAT layer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct GatShape {
    /// Input features (F).
    pub d_in: usize,
    /// Heads (H).
    pub heads: usize,
    /// Channels per head (c); `F' = H c`.
    pub channels: usize,
}

impl GatShape {
    /// Output features `F'`.
    pub(crate) fn d_out(&self) -> usize {
        self.heads * self.channels
    }

    /// `[W_c | W_n]` (`[F, 2F']`, layer order) with both halves' columns in head-minor order.
    pub(crate) fn head_minor(&self, w_cat: &[f32]) -> Vec<f32> {
        let (h, c, d) = (self.heads, self.channels, self.d_out());
        let mut out = vec![0f32; w_cat.len()];
        for (src, dst) in w_cat.chunks_exact(d).zip(out.chunks_exact_mut(d)) {
            for z in 0..h {
                for t in 0..c {
                    dst[t * h + z] = src[z * c + t];
                }
            }
        }
        out
    }

    /// The inverse of [`GatShape::head_minor`].
    pub(crate) fn layer_order(&self, w: &[f32]) -> Vec<f32> {
        let (h, c, d) = (self.heads, self.channels, self.d_out());
        let mut out = vec![0f32; w.len()];
        for (src, dst) in w.chunks_exact(d).zip(out.chunks_exact_mut(d)) {
            for z in 0..h {
                for t in 0..c {
                    dst[z * c + t] = src[t * h + z];
                }
            }
        }
        out
    }
}

/// Calls `$f::<H>` with the head count `H` as a constant for the common counts, so that the
/// per-head loops compile to whole vectors (with a count known only at run time the compiler
/// vectorises them for long runs and leaves 8 or 16 heads to a 4-lane remainder loop), and
/// `$f::<0>` (the count read from the shape) otherwise. The same arithmetic either way.
macro_rules! by_heads {
    ($heads:expr, $f:ident($($arg:expr),* $(,)?)) => {
        match $heads {
            8 => $f::<8>($($arg),*),
            16 => $f::<16>($($arg),*),
            _ => $f::<0>($($arg),*),
        }
    };
}

/// The head count of a kernel specialised by [`by_heads`]: `H`, or the shape's when `H` is 0.
#[inline(always)]
fn heads_of<const H: usize>(shape: GatShape) -> usize {
    if H == 0 { shape.heads } else { H }
}

/// One chunk of graphs: `rows = graphs * nodes` rows and each row's `k` neighbours (node
/// indices within the row's graph).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Chunk<'a> {
    /// Nodes per graph.
    pub nodes: usize,
    /// Neighbours per node.
    pub k: usize,
    /// `[rows * k]`: the neighbours.
    pub neighbours: &'a [u32],
}

impl<'a> Chunk<'a> {
    /// A chunk of `nodes`-node graphs whose rows have `k` neighbours each.
    pub(crate) fn new(nodes: usize, k: usize, neighbours: &'a [u32]) -> Self {
        Chunk {
            nodes,
            k,
            neighbours,
        }
    }

    /// The chunk row of the `m`-th neighbour of row `r`.
    #[inline(always)]
    pub(crate) fn neighbour(&self, r: usize, m: usize) -> usize {
        (r / self.nodes) * self.nodes + self.neighbours[r * self.k + m] as usize
    }

    /// The chunk rows of row `r`'s neighbours into `rows`.
    #[inline(always)]
    fn neighbour_rows(&self, r: usize, rows: &mut [usize]) {
        let base = (r / self.nodes) * self.nodes;
        for (o, &j) in rows
            .iter_mut()
            .zip(&self.neighbours[r * self.k..(r + 1) * self.k])
        {
            *o = base + j as usize;
        }
    }
}

/// What the forward pass of a chunk keeps for the backward pass.
#[derive(Clone, Copy)]
pub(crate) struct Saved<'a> {
    /// `[rows, 2F']`: `P | Q`, head-minor.
    pub y: &'a [f32],
    /// `[rows, 2H]`: `sp | sq`.
    pub scores: &'a [f32],
    /// `[rows, F']`: the layer's output (before its batch norm), layer order.
    pub z: &'a [f32],
}

/// The forward pass of a chunk: projections `y`, scores and output `z`.
///
/// `h` is `[rows, F]`, `w` `[F, 2F']` (`W_c | W_n`, head-minor), `a` `[c, H]`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn forward(
    h: &[f32],
    shape: GatShape,
    w: &[f32],
    a: &[f32],
    chunk: Chunk<'_>,
    slope: f32,
    y: &mut [f32],
    scores: &mut [f32],
    z: &mut [f32],
) {
    let d_out = shape.d_out();
    let rows = z.len() / d_out;
    matmul(
        y,
        Operand::new(h, rows, shape.d_in),
        Operand::new(w, shape.d_in, 2 * d_out),
        false,
    );
    project_scores(y, shape, a, scores);
    aggregate(y, scores, shape, chunk, slope, z);
}

dispatch_wide! {
    /// `scores[r] = [P_r a | Q_r a]` per head.
    fn project_scores(y: &[f32], shape: GatShape, a: &[f32], scores: &mut [f32]) -> () => project_scores_body
}

#[inline(always)]
fn project_scores_body(y: &[f32], shape: GatShape, a: &[f32], scores: &mut [f32]) {
    by_heads!(shape.heads, project_scores_rows(y, shape, a, scores))
}

#[inline(always)]
fn project_scores_rows<const H: usize>(y: &[f32], shape: GatShape, a: &[f32], scores: &mut [f32]) {
    let heads = heads_of::<H>(shape);
    let d_out = heads * shape.channels;
    for (yr, sr) in y
        .chunks_exact(2 * d_out)
        .zip(scores.chunks_exact_mut(2 * heads))
    {
        for (v, s) in yr.chunks_exact(d_out).zip(sr.chunks_exact_mut(heads)) {
            s.fill(0.0);
            for (vt, at) in v.chunks_exact(heads).zip(a.chunks_exact(heads)) {
                for ((o, &x), &w) in s.iter_mut().zip(vt).zip(at) {
                    *o += x * w;
                }
            }
        }
    }
}

/// One row's attention: its neighbours' rows, the scores before the LeakyReLU and the
/// weights (both `[k, H]`).
struct Attention {
    rows: Vec<usize>,
    pre: Vec<f32>,
    alpha: Vec<f32>,
    max: Vec<f32>,
    sum: Vec<f32>,
}

impl Attention {
    fn new(shape: GatShape, k: usize) -> Self {
        Attention {
            rows: vec![0; k],
            pre: vec![0f32; k * shape.heads],
            alpha: vec![0f32; k * shape.heads],
            max: vec![0f32; shape.heads],
            sum: vec![0f32; shape.heads],
        }
    }

    /// Computes the attention of row `r` from the chunk's scores.
    #[inline(always)]
    fn of_row(&mut self, scores: &[f32], heads: usize, chunk: Chunk<'_>, r: usize, slope: f32) {
        chunk.neighbour_rows(r, &mut self.rows);
        let sp = &scores[r * 2 * heads..r * 2 * heads + heads];
        for ((&j, pre), alpha) in self
            .rows
            .iter()
            .zip(self.pre.chunks_exact_mut(heads))
            .zip(self.alpha.chunks_exact_mut(heads))
        {
            let sq = &scores[j * 2 * heads + heads..(j + 1) * 2 * heads];
            for (((p, a), &x), &y) in pre.iter_mut().zip(alpha.iter_mut()).zip(sp).zip(sq) {
                *p = x + y;
                *a = lrelu(x + y, slope);
            }
        }
        // (Sliced to `heads`, so that a constant head count bounds the loops.)
        softmax_columns(
            &mut self.alpha,
            chunk.k,
            heads,
            &mut self.max[..heads],
            &mut self.sum[..heads],
        );
    }
}

dispatch_wide! {
    /// `z_r = LeakyReLU(P_r + sum_m alpha_rm Q_j(r, m))` for every row of the chunk.
    fn aggregate(
        y: &[f32],
        scores: &[f32],
        shape: GatShape,
        chunk: Chunk<'_>,
        slope: f32,
        z: &mut [f32],
    ) -> () => aggregate_body
}

#[inline(always)]
fn aggregate_body(
    y: &[f32],
    scores: &[f32],
    shape: GatShape,
    chunk: Chunk<'_>,
    slope: f32,
    z: &mut [f32],
) {
    by_heads!(
        shape.heads,
        aggregate_rows(y, scores, shape, chunk, slope, z)
    )
}

#[inline(always)]
fn aggregate_rows<const H: usize>(
    y: &[f32],
    scores: &[f32],
    shape: GatShape,
    chunk: Chunk<'_>,
    slope: f32,
    z: &mut [f32],
) {
    let (heads, c) = (heads_of::<H>(shape), shape.channels);
    let d_out = heads * c;
    let mut att = Attention::new(shape, chunk.k);
    let mut acc = vec![0f32; d_out];
    for (r, out) in z.chunks_exact_mut(d_out).enumerate() {
        att.of_row(scores, heads, chunk, r, slope);
        // The weights sum to one, so the centre term passes through unchanged.
        acc.copy_from_slice(&y[r * 2 * d_out..r * 2 * d_out + d_out]);
        for (&j, alpha) in att.rows.iter().zip(att.alpha.chunks_exact(heads)) {
            let q = &y[j * 2 * d_out + d_out..(j + 1) * 2 * d_out];
            for (acc_t, q_t) in acc.chunks_exact_mut(heads).zip(q.chunks_exact(heads)) {
                for ((o, &w), &v) in acc_t.iter_mut().zip(alpha).zip(q_t) {
                    *o += w * v;
                }
            }
        }
        for (t, acc_t) in acc.chunks_exact(heads).enumerate() {
            for (zi, &v) in acc_t.iter().enumerate() {
                out[zi * c + t] = lrelu(v, slope);
            }
        }
    }
}

/// The gradients of a chunk's forward pass, from `g_z` at its output.
pub(crate) struct Grads<'a> {
    /// `[rows, F]`: the input gradient, when wanted (not for a branch's first layer).
    pub h: Option<&'a mut [f32]>,
    /// `[F, 2F']`, head-minor: added to.
    pub w: &'a mut [f32],
    /// `[c, H]`: added to.
    pub a: &'a mut [f32],
}

/// The backward pass of a chunk.
#[allow(clippy::too_many_arguments)]
pub(crate) fn backward(
    h: &[f32],
    saved: Saved<'_>,
    g_z: &[f32],
    shape: GatShape,
    w: &[f32],
    a: &[f32],
    chunk: Chunk<'_>,
    slope: f32,
    grads: Grads<'_>,
) {
    let d_out = shape.d_out();
    let rows = g_z.len() / d_out;
    let mut g_y = vec![0f32; rows * 2 * d_out];
    let mut g_scores = vec![0f32; rows * 2 * shape.heads];
    scatter_grads(saved, g_z, shape, chunk, slope, &mut g_y, &mut g_scores);
    fold_score_grads(saved.y, &g_scores, shape, a, &mut g_y, grads.a);
    if let Some(g_h) = grads.h {
        matmul(
            g_h,
            Operand::new(&g_y, rows, 2 * d_out),
            Operand::transposed(w, 2 * d_out, shape.d_in),
            false,
        );
    }
    matmul(
        grads.w,
        Operand::transposed(h, shape.d_in, rows),
        Operand::new(&g_y, rows, 2 * d_out),
        true,
    );
}

dispatch_wide! {
    /// The gradients at `P | Q` (`g_y`) and at the scores (`g_scores`) of every row.
    fn scatter_grads(
        saved: Saved<'_>,
        g_z: &[f32],
        shape: GatShape,
        chunk: Chunk<'_>,
        slope: f32,
        g_y: &mut [f32],
        g_scores: &mut [f32],
    ) -> () => scatter_grads_body
}

#[inline(always)]
fn scatter_grads_body(
    saved: Saved<'_>,
    g_z: &[f32],
    shape: GatShape,
    chunk: Chunk<'_>,
    slope: f32,
    g_y: &mut [f32],
    g_scores: &mut [f32],
) {
    by_heads!(
        shape.heads,
        scatter_grads_rows(saved, g_z, shape, chunk, slope, g_y, g_scores)
    )
}

#[inline(always)]
fn scatter_grads_rows<const H: usize>(
    saved: Saved<'_>,
    g_z: &[f32],
    shape: GatShape,
    chunk: Chunk<'_>,
    slope: f32,
    g_y: &mut [f32],
    g_scores: &mut [f32],
) {
    let (heads, c, k) = (heads_of::<H>(shape), shape.channels, chunk.k);
    let d_out = heads * c;
    let mut att = Attention::new(shape, k);
    let mut dot_buffer = vec![0f32; heads];
    let dot = &mut dot_buffer[..heads];
    let mut g_acc = vec![0f32; d_out];
    let mut g_alpha = vec![0f32; k * heads];
    for (r, (gz, zr)) in g_z
        .chunks_exact(d_out)
        .zip(saved.z.chunks_exact(d_out))
        .enumerate()
    {
        att.of_row(saved.scores, heads, chunk, r, slope);
        // Through the output LeakyReLU (z and its argument share their sign), to head-minor.
        for zi in 0..heads {
            for t in 0..c {
                let (g, v) = (gz[zi * c + t], zr[zi * c + t]);
                g_acc[t * heads + zi] = if v >= 0.0 { g } else { g * slope };
            }
        }
        for (o, &g) in g_y[r * 2 * d_out..r * 2 * d_out + d_out]
            .iter_mut()
            .zip(&g_acc)
        {
            *o += g;
        }
        for ((&j, alpha), ga) in att
            .rows
            .iter()
            .zip(att.alpha.chunks_exact(heads))
            .zip(g_alpha.chunks_exact_mut(heads))
        {
            let q = &saved.y[j * 2 * d_out + d_out..(j + 1) * 2 * d_out];
            ga.fill(0.0);
            for (g_t, q_t) in g_acc.chunks_exact(heads).zip(q.chunks_exact(heads)) {
                for ((o, &g), &v) in ga.iter_mut().zip(g_t).zip(q_t) {
                    *o += g * v;
                }
            }
            let g_q = &mut g_y[j * 2 * d_out + d_out..(j + 1) * 2 * d_out];
            for (o_t, g_t) in g_q.chunks_exact_mut(heads).zip(g_acc.chunks_exact(heads)) {
                for ((o, &w), &g) in o_t.iter_mut().zip(alpha).zip(g_t) {
                    *o += w * g;
                }
            }
        }
        // Softmax over the neighbours, then the score's LeakyReLU.
        dot.fill(0.0);
        for (alpha, ga) in att
            .alpha
            .chunks_exact(heads)
            .zip(g_alpha.chunks_exact(heads))
        {
            for ((d, &w), &g) in dot.iter_mut().zip(alpha).zip(ga) {
                *d += w * g;
            }
        }
        for (((&j, alpha), ga), pre) in att
            .rows
            .iter()
            .zip(att.alpha.chunks_exact(heads))
            .zip(g_alpha.chunks_exact_mut(heads))
            .zip(att.pre.chunks_exact(heads))
        {
            for (((g, &w), &d), &p) in ga.iter_mut().zip(alpha).zip(dot.iter()).zip(pre) {
                let v = w * (*g - d);
                *g = if p >= 0.0 { v } else { v * slope };
            }
            let g_sq = &mut g_scores[j * 2 * heads + heads..(j + 1) * 2 * heads];
            for (o, &g) in g_sq.iter_mut().zip(ga.iter()) {
                *o += g;
            }
            let g_sp = &mut g_scores[r * 2 * heads..r * 2 * heads + heads];
            for (o, &g) in g_sp.iter_mut().zip(ga.iter()) {
                *o += g;
            }
        }
    }
}

dispatch_wide! {
    /// Adds the score gradients to `P | Q` (`sp = P a`, `sq = Q a`) and to `a`.
    fn fold_score_grads(
        y: &[f32],
        g_scores: &[f32],
        shape: GatShape,
        a: &[f32],
        g_y: &mut [f32],
        g_a: &mut [f32],
    ) -> () => fold_score_grads_body
}

#[inline(always)]
fn fold_score_grads_body(
    y: &[f32],
    g_scores: &[f32],
    shape: GatShape,
    a: &[f32],
    g_y: &mut [f32],
    g_a: &mut [f32],
) {
    by_heads!(
        shape.heads,
        fold_score_grads_rows(y, g_scores, shape, a, g_y, g_a)
    )
}

#[inline(always)]
fn fold_score_grads_rows<const H: usize>(
    y: &[f32],
    g_scores: &[f32],
    shape: GatShape,
    a: &[f32],
    g_y: &mut [f32],
    g_a: &mut [f32],
) {
    let heads = heads_of::<H>(shape);
    let d_out = heads * shape.channels;
    for ((yr, gs), gy) in y
        .chunks_exact(2 * d_out)
        .zip(g_scores.chunks_exact(2 * heads))
        .zip(g_y.chunks_exact_mut(2 * d_out))
    {
        for ((v, g), gv) in yr
            .chunks_exact(d_out)
            .zip(gs.chunks_exact(heads))
            .zip(gy.chunks_exact_mut(d_out))
        {
            for (((gv_t, v_t), a_t), ga_t) in gv
                .chunks_exact_mut(heads)
                .zip(v.chunks_exact(heads))
                .zip(a.chunks_exact(heads))
                .zip(g_a.chunks_exact_mut(heads))
            {
                for ((((o, &x), &w), ga), &gz) in gv_t
                    .iter_mut()
                    .zip(v_t)
                    .zip(a_t)
                    .zip(ga_t.iter_mut())
                    .zip(g)
                {
                    *o += gz * w;
                    *ga += gz * x;
                }
            }
        }
    }
}
