//! The GAT layer's attention over the kNN edges, forward and backward, one chunk of graphs at
//! a time (see [`crate::GatConv`] for the function).
//!
//! Per node `i` with projections `P = h W_c`, `Q = h W_n` (`[rows, F']`, head `z` owning
//! channels `z c .. z c + c`) and scores `sp_i = P_i a`, `sq_j = Q_j a` per head:
//! `alpha_ij = softmax_j(LeakyReLU(sp_i + sq_j))`, output `LeakyReLU(P_i + sum_j alpha_ij Q_j)`.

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
}

/// What the forward pass of a chunk keeps for the backward pass.
#[derive(Clone, Copy)]
pub(crate) struct Saved<'a> {
    /// `[rows, 2F']`: `P | Q`.
    pub y: &'a [f32],
    /// `[rows, 2H]`: `sp | sq`.
    pub scores: &'a [f32],
    /// `[rows, F']`: the layer's output (before its batch norm).
    pub z: &'a [f32],
}

/// The forward pass of a chunk: projections `y`, scores and output `z`.
///
/// `h` is `[rows, F]`, `w_cat` `[F, 2F']` (`W_c | W_n`), `a` `[c, H]`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn forward(
    h: &[f32],
    shape: GatShape,
    w_cat: &[f32],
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
        Operand::new(w_cat, shape.d_in, 2 * d_out),
        false,
    );
    project_scores(y, shape, a, scores);
    aggregate(y, scores, shape, chunk, slope, z);
}

/// `scores[r] = [P_r a | Q_r a]` per head.
fn project_scores(y: &[f32], shape: GatShape, a: &[f32], scores: &mut [f32]) {
    let (heads, c) = (shape.heads, shape.channels);
    let d_out = shape.d_out();
    for (yr, sr) in y
        .chunks_exact(2 * d_out)
        .zip(scores.chunks_exact_mut(2 * heads))
    {
        for (half, s) in sr.chunks_exact_mut(heads).enumerate() {
            let v = &yr[half * d_out..(half + 1) * d_out];
            for (zi, s) in s.iter_mut().enumerate() {
                *s = (0..c).map(|t| v[zi * c + t] * a[t * heads + zi]).sum();
            }
        }
    }
}

/// One row's attention: scores before the LeakyReLU and weights (`[k, H]`), and each
/// channel's weight (`[k, F']`).
struct Attention {
    pre: Vec<f32>,
    alpha: Vec<f32>,
    per_channel: Vec<f32>,
    work: Vec<f32>,
}

impl Attention {
    fn new(shape: GatShape, k: usize) -> Self {
        Attention {
            pre: vec![0f32; k * shape.heads],
            alpha: vec![0f32; k * shape.heads],
            per_channel: vec![0f32; k * shape.d_out()],
            work: vec![0f32; 2 * shape.heads],
        }
    }

    /// Computes the attention of row `r` from the chunk's scores.
    #[inline(always)]
    fn of_row(&mut self, scores: &[f32], shape: GatShape, chunk: Chunk<'_>, r: usize, slope: f32) {
        let heads = shape.heads;
        let sp = &scores[r * 2 * heads..r * 2 * heads + heads];
        for m in 0..chunk.k {
            let j = chunk.neighbour(r, m);
            let sq = &scores[j * 2 * heads + heads..(j + 1) * 2 * heads];
            for zi in 0..heads {
                let s = sp[zi] + sq[zi];
                self.pre[m * heads + zi] = s;
                self.alpha[m * heads + zi] = lrelu(s, slope);
            }
        }
        let (max, sum) = self.work.split_at_mut(heads);
        softmax_columns(&mut self.alpha, chunk.k, heads, max, sum);
        let (d_out, c) = (shape.d_out(), shape.channels);
        for m in 0..chunk.k {
            for zi in 0..heads {
                let w = self.alpha[m * heads + zi];
                self.per_channel[m * d_out + zi * c..m * d_out + (zi + 1) * c].fill(w);
            }
        }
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
    let (d_out, k) = (shape.d_out(), chunk.k);
    let mut att = Attention::new(shape, k);
    for (r, out) in z.chunks_exact_mut(d_out).enumerate() {
        att.of_row(scores, shape, chunk, r, slope);
        // The weights sum to one, so the centre term passes through unchanged.
        out.copy_from_slice(&y[r * 2 * d_out..r * 2 * d_out + d_out]);
        for m in 0..k {
            let j = chunk.neighbour(r, m);
            let q = &y[j * 2 * d_out + d_out..(j + 1) * 2 * d_out];
            let w = &att.per_channel[m * d_out..(m + 1) * d_out];
            for ((o, &wv), &qv) in out.iter_mut().zip(w).zip(q) {
                *o += wv * qv;
            }
        }
        for o in out.iter_mut() {
            *o = lrelu(*o, slope);
        }
    }
}

/// The gradients of a chunk's forward pass, from `g_z` at its output.
pub(crate) struct Grads<'a> {
    /// `[rows, F]`: the input gradient, when wanted (not for a branch's first layer).
    pub h: Option<&'a mut [f32]>,
    /// `[F, 2F']`: added to.
    pub w_cat: &'a mut [f32],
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
    w_cat: &[f32],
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
            Operand::transposed(w_cat, 2 * d_out, shape.d_in),
            false,
        );
    }
    matmul(
        grads.w_cat,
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
    let (d_out, heads, c, k) = (shape.d_out(), shape.heads, shape.channels, chunk.k);
    let mut att = Attention::new(shape, k);
    let mut dot = vec![0f32; heads];
    let mut g_acc = vec![0f32; d_out];
    let mut g_alpha = vec![0f32; k * heads];
    let mut product = vec![0f32; d_out];
    let rows = g_z.len() / d_out;
    for r in 0..rows {
        att.of_row(saved.scores, shape, chunk, r, slope);
        // Through the output LeakyReLU (z and its argument share their sign).
        for ((g, &gz), &zv) in g_acc
            .iter_mut()
            .zip(&g_z[r * d_out..(r + 1) * d_out])
            .zip(&saved.z[r * d_out..(r + 1) * d_out])
        {
            *g = if zv >= 0.0 { gz } else { gz * slope };
        }
        for (o, &g) in g_y[r * 2 * d_out..r * 2 * d_out + d_out]
            .iter_mut()
            .zip(&g_acc)
        {
            *o += g;
        }
        for m in 0..k {
            let j = chunk.neighbour(r, m);
            let q = &saved.y[j * 2 * d_out + d_out..(j + 1) * 2 * d_out];
            for ((p, &g), &qv) in product.iter_mut().zip(&g_acc).zip(q) {
                *p = g * qv;
            }
            for (zi, ga) in g_alpha[m * heads..(m + 1) * heads].iter_mut().enumerate() {
                *ga = product[zi * c..(zi + 1) * c].iter().sum();
            }
            let w = &att.per_channel[m * d_out..(m + 1) * d_out];
            for ((o, &wv), &g) in g_y[j * 2 * d_out + d_out..(j + 1) * 2 * d_out]
                .iter_mut()
                .zip(w)
                .zip(&g_acc)
            {
                *o += wv * g;
            }
        }
        // Softmax over the neighbours, then the score's LeakyReLU.
        dot.fill(0.0);
        for m in 0..k {
            for zi in 0..heads {
                dot[zi] += att.alpha[m * heads + zi] * g_alpha[m * heads + zi];
            }
        }
        for m in 0..k {
            let j = chunk.neighbour(r, m);
            for zi in 0..heads {
                let at = m * heads + zi;
                let g = att.alpha[at] * (g_alpha[at] - dot[zi]);
                let g = if att.pre[at] >= 0.0 { g } else { g * slope };
                g_scores[r * 2 * heads + zi] += g;
                g_scores[j * 2 * heads + heads + zi] += g;
            }
        }
    }
}

/// Adds the score gradients to `P | Q` (`sp = P a`, `sq = Q a`) and to `a`.
fn fold_score_grads(
    y: &[f32],
    g_scores: &[f32],
    shape: GatShape,
    a: &[f32],
    g_y: &mut [f32],
    g_a: &mut [f32],
) {
    let (heads, c, d_out) = (shape.heads, shape.channels, shape.d_out());
    for ((yr, gs), gy) in y
        .chunks_exact(2 * d_out)
        .zip(g_scores.chunks_exact(2 * heads))
        .zip(g_y.chunks_exact_mut(2 * d_out))
    {
        for half in 0..2 {
            let v = &yr[half * d_out..(half + 1) * d_out];
            let g = &gs[half * heads..(half + 1) * heads];
            let gv = &mut gy[half * d_out..(half + 1) * d_out];
            for zi in 0..heads {
                for t in 0..c {
                    gv[zi * c + t] += g[zi] * a[t * heads + zi];
                    g_a[t * heads + zi] += g[zi] * v[zi * c + t];
                }
            }
        }
    }
}
