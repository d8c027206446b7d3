//! The GAT layer's attention over the kNN edges, forward and backward, one chunk of graphs at
//! a time (see [`crate::GatConv`] for the function).
//!
//! Per node `i` with projections `P = h W_c`, `Q = h W_n` (`[rows, F']`) and scores
//! `sp_i = P_i a`, `sq_j = Q_j a` per head: `alpha_ij = softmax_j(LeakyReLU(sp_i + sq_j))`,
//! output `LeakyReLU(P_i + sum_j alpha_ij Q_j)`. Inside the kernels `P` and `Q` are kept in
//! head-minor channel order (channel `t` of head `z` at `t H + z`, the layout of `a`), so
//! that every loop runs over the heads with one weight per head and no sum runs across a
//! vector; the layer's output is written in its own order (`z c + t`).

use super::activation::{lrelu, softmax_columns};
use super::gemm::{Operand, matmul};
use super::halves::{Halves, HalvesMut};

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
        self.reorder(w_cat, true)
    }

    /// The inverse of [`GatShape::head_minor`].
    pub(crate) fn layer_order(&self, w: &[f32]) -> Vec<f32> {
        self.reorder(w, false)
    }

    /// Moves the columns of every `F'`-wide block of `w` between layer order (channel `t` of
    /// head `z` at `z c + t`) and head-minor order (at `t H + z`).
    fn reorder(&self, w: &[f32], to_head_minor: bool) -> Vec<f32> {
        let (h, c, d) = (self.heads, self.channels, self.d_out());
        let mut out = vec![0f32; w.len()];
        for (src, dst) in w.chunks_exact(d).zip(out.chunks_exact_mut(d)) {
            for z in 0..h {
                for t in 0..c {
                    let (layer, minor) = (z * c + t, t * h + z);
                    if to_head_minor {
                        dst[minor] = src[layer];
                    } else {
                        dst[layer] = src[minor];
                    }
                }
            }
        }
        out
    }
}

/// The head count of a kernel specialised by head count (`dispatch_wide!`'s `by_heads`):
/// `H`, or the shape's when `H` is 0.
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

crate::simd::dispatch_wide! {
    /// `scores[r] = [P_r a | Q_r a]` per head.
    fn project_scores<const H: usize>(
        y: &[f32],
        shape: GatShape,
        a: &[f32],
        scores: &mut [f32],
    ) by_heads(shape.heads) {
        let heads = heads_of::<H>(shape);
        let d_out = heads * shape.channels;
        for (yr, sr) in y
            .chunks_exact(2 * d_out)
            .zip(scores.chunks_exact_mut(2 * heads))
        {
            for (v, s) in yr.chunks_exact(d_out).zip(sr.chunks_exact_mut(heads)) {
                piece_dots(s, v, a);
            }
        }
    }
}

/// One row's attention: its neighbours' rows, the scores before the LeakyReLU and the
/// weights (both `[k, H]`), and the weights repeated over the channels (`[k, F']`,
/// head-minor like `P` and `Q`).
///
/// The kernels run every per-head product over whole rows (the weights repeated, or the
/// centre score repeated over the neighbours): on `H`-long pieces of a row, the compiler
/// vectorises across the pieces with gathers instead of along them.
struct Attention {
    rows: Vec<usize>,
    pre: Vec<f32>,
    alpha: Vec<f32>,
    repeated: Vec<f32>,
    centre: Vec<f32>,
}

impl Attention {
    fn new(shape: GatShape, k: usize) -> Self {
        Attention {
            rows: vec![0; k],
            pre: vec![0f32; k * shape.heads],
            alpha: vec![0f32; k * shape.heads],
            repeated: vec![0f32; k * shape.d_out()],
            centre: vec![0f32; k * shape.heads],
        }
    }

    /// Computes the attention of row `r` from the chunk's scores.
    #[inline(always)]
    fn of_row(&mut self, scores: &[f32], heads: usize, chunk: Chunk<'_>, r: usize, slope: f32) {
        chunk.neighbour_rows(r, &mut self.rows);
        let scores = Halves::new(scores, heads);
        for (&j, pre) in self.rows.iter().zip(self.pre.chunks_exact_mut(heads)) {
            pre.copy_from_slice(scores.neighbour(j));
        }
        repeat(&mut self.centre, scores.centre(r));
        add(&mut self.pre, &self.centre);
        for (a, &p) in self.alpha.iter_mut().zip(&self.pre) {
            *a = lrelu(p, slope);
        }
        softmax_columns(&mut self.alpha, chunk.k, heads);
        let d_out = self.repeated.len() / chunk.k;
        for (rep, alpha) in self
            .repeated
            .chunks_exact_mut(d_out)
            .zip(self.alpha.chunks_exact(heads))
        {
            repeat(rep, alpha);
        }
    }
}

crate::simd::dispatch_wide! {
    /// `z_r = LeakyReLU(P_r + sum_m alpha_rm Q_j(r, m))` for every row of the chunk.
    fn aggregate<const H: usize>(
        y: &[f32],
        scores: &[f32],
        shape: GatShape,
        chunk: Chunk<'_>,
        slope: f32,
        z: &mut [f32],
    ) by_heads(shape.heads) {
        let (heads, c) = (heads_of::<H>(shape), shape.channels);
        let d_out = heads * c;
        let y = Halves::new(y, d_out);
        let mut att = Attention::new(shape, chunk.k);
        let mut acc = vec![0f32; d_out];
        for (r, out) in z.chunks_exact_mut(d_out).enumerate() {
            att.of_row(scores, heads, chunk, r, slope);
            // The weights sum to one, so the centre term passes through unchanged.
            acc.copy_from_slice(y.centre(r));
            for (&j, alpha) in att.rows.iter().zip(att.repeated.chunks_exact(d_out)) {
                add_product(&mut acc, alpha, y.neighbour(j));
            }
            for (t, acc_t) in acc.chunks_exact(heads).enumerate() {
                for (zi, &v) in acc_t.iter().enumerate() {
                    out[zi * c + t] = lrelu(v, slope);
                }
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

crate::simd::dispatch_wide! {
    /// The gradients at `P | Q` (`g_y`) and at the scores (`g_scores`) of every row.
    fn scatter_grads<const H: usize>(
        saved: Saved<'_>,
        g_z: &[f32],
        shape: GatShape,
        chunk: Chunk<'_>,
        slope: f32,
        g_y: &mut [f32],
        g_scores: &mut [f32],
    ) by_heads(shape.heads) {
        let (heads, c, k) = (heads_of::<H>(shape), shape.channels, chunk.k);
        let d_out = heads * c;
        let mut att = Attention::new(shape, k);
        let mut dot_buffer = vec![0f32; heads];
        let dot = &mut dot_buffer[..heads];
        let mut g_acc = vec![0f32; d_out];
        let mut g_alpha = vec![0f32; k * heads];
        let mut dots = vec![0f32; k * heads];
        let y = Halves::new(saved.y, d_out);
        let (mut g_y, mut g_scores) = (HalvesMut::new(g_y, d_out), HalvesMut::new(g_scores, heads));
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
            add(g_y.centre(r), &g_acc);
            for ((&j, alpha), ga) in att
                .rows
                .iter()
                .zip(att.repeated.chunks_exact(d_out))
                .zip(g_alpha.chunks_exact_mut(heads))
            {
                piece_dots(ga, &g_acc, y.neighbour(j));
                add_product(g_y.neighbour(j), alpha, &g_acc);
            }
            // Softmax over the neighbours, then the score's LeakyReLU.
            piece_dots(dot, &att.alpha, &g_alpha);
            repeat(&mut dots, dot);
            for (((g, &w), &d), &p) in g_alpha.iter_mut().zip(&att.alpha).zip(&dots).zip(&att.pre) {
                let v = w * (*g - d);
                *g = if p >= 0.0 { v } else { v * slope };
            }
            for (&j, ga) in att.rows.iter().zip(g_alpha.chunks_exact(heads)) {
                add(g_scores.neighbour(j), ga);
                add(g_scores.centre(r), ga);
            }
        }
    }
}

crate::simd::dispatch_wide! {
    /// Adds the score gradients to `P | Q` (`sp = P a`, `sq = Q a`) and to `a`.
    fn fold_score_grads<const H: usize>(
        y: &[f32],
        g_scores: &[f32],
        shape: GatShape,
        a: &[f32],
        g_y: &mut [f32],
        g_a: &mut [f32],
    ) by_heads(shape.heads) {
        let heads = heads_of::<H>(shape);
        let d_out = heads * shape.channels;
        let mut repeated = vec![0f32; d_out];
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
                repeat(&mut repeated, g);
                add_product(gv, &repeated, a);
                add_product(g_a, &repeated, v);
            }
        }
    }
}

/// Values per piece of [`add_product`], [`add`] and [`piece_dots`]: their loops run over
/// fixed-size arrays, which compile to whole vector operations whatever the slice length.
const PIECE: usize = 8;

/// `out += a * b`, element by element. (A function of its own, so that the compiler knows
/// that `out` overlaps neither input and keeps the loop on whole vectors.)
#[inline(always)]
fn add_product(out: &mut [f32], a: &[f32], b: &[f32]) {
    let n = out.len().min(a.len()).min(b.len());
    let whole = n - n % PIECE;
    let (out_whole, out_rest) = out[..n].split_at_mut(whole);
    for ((o, x), y) in out_whole
        .as_chunks_mut::<PIECE>()
        .0
        .iter_mut()
        .zip(a[..whole].as_chunks::<PIECE>().0)
        .zip(b[..whole].as_chunks::<PIECE>().0)
    {
        for l in 0..PIECE {
            o[l] += x[l] * y[l];
        }
    }
    for ((o, &x), &y) in out_rest.iter_mut().zip(&a[whole..n]).zip(&b[whole..n]) {
        *o += x * y;
    }
}

/// `out += a`, element by element (see [`add_product`]).
#[inline(always)]
fn add(out: &mut [f32], a: &[f32]) {
    let n = out.len().min(a.len());
    let whole = n - n % PIECE;
    let (out_whole, out_rest) = out[..n].split_at_mut(whole);
    for (o, x) in out_whole
        .as_chunks_mut::<PIECE>()
        .0
        .iter_mut()
        .zip(a[..whole].as_chunks::<PIECE>().0)
    {
        for l in 0..PIECE {
            o[l] += x[l];
        }
    }
    for (o, &x) in out_rest.iter_mut().zip(&a[whole..n]) {
        *o += x;
    }
}

/// `out[z] = sum_t a[t H + z] b[t H + z]` with `H = out.len()`, `t` over the `H`-long pieces
/// of `a` and `b` in order: per head, a dot product over the channels (or neighbours).
///
/// The sums run in [`PIECE`]-lane arrays along the heads: accumulating into `out` over a
/// loop of pieces, the compiler kept each head in a scalar register.
#[inline(always)]
fn piece_dots(out: &mut [f32], a: &[f32], b: &[f32]) {
    let h = out.len();
    let pieces = (a.len().min(b.len())) / h.max(1);
    if !h.is_multiple_of(PIECE) {
        out.fill(0.0);
        for (at, bt) in a.chunks_exact(h).zip(b.chunks_exact(h)) {
            add_product(out, at, bt);
        }
        return;
    }
    for (z0, o) in out.as_chunks_mut::<PIECE>().0.iter_mut().enumerate() {
        let mut acc = [0f32; PIECE];
        for t in 0..pieces {
            let at = t * h + z0 * PIECE;
            let (x, y) = (&a[at..at + PIECE], &b[at..at + PIECE]);
            for l in 0..PIECE {
                acc[l] += x[l] * y[l];
            }
        }
        *o = acc;
    }
}

/// `out` filled with copies of `piece`.
#[inline(always)]
fn repeat(out: &mut [f32], piece: &[f32]) {
    for o in out.chunks_exact_mut(piece.len()) {
        o.copy_from_slice(piece);
    }
}
