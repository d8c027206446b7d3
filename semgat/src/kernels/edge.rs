//! The EdgeConv layer with its batch norm, LeakyReLU and max over the neighbours, forward and
//! backward, one chunk of graphs at a time (see [`crate::EdgeConv`]).
//!
//! Edge `(i, m)` of node `i` and its `m`-th neighbour `j` has the value `x = P_i + Q_j`
//! (`P = h W_c`, `Q = h W_n`); the batch norm's statistics run over every edge of the batch.

use super::activation::lrelu;
use super::gat::Chunk;
use super::gemm::{Operand, matmul};
use super::halves::{Halves, HalvesMut};
use super::norm::{NormGrad, NormMap, grad_at_map};
use crate::dropout::Mask;

/// `y = h [W_c | W_n]` (`[rows, 2F']`) of a chunk.
pub(crate) fn project(h: &[f32], d_in: usize, w_cat: &[f32], y: &mut [f32]) {
    let cols = w_cat.len() / d_in.max(1);
    let rows = y.len() / cols.max(1);
    matmul(
        y,
        Operand::new(h, rows, d_in),
        Operand::new(w_cat, d_in, cols),
        false,
    );
}

/// Per channel, the sum over the chunk's edges of `x - centre` (`power` 1) or of its square
/// (`power` 2).
pub(crate) fn edge_sums(y: &[f32], chunk: Chunk<'_>, centre: &[f32], power: u8) -> Vec<f64> {
    let d_out = centre.len();
    let mut sums = vec![0f64; d_out];
    let mut row = vec![0f32; d_out];
    let rows = y.len() / (2 * d_out);
    let y = Halves::new(y, d_out);
    for r in 0..rows {
        row.fill(0.0);
        let p = y.centre(r);
        for m in 0..chunk.k {
            let q = y.neighbour(chunk.neighbour(r, m));
            for c in 0..d_out {
                let d = (p[c] + q[c]) - centre[c];
                row[c] += if power == 1 { d } else { d * d };
            }
        }
        for (s, &v) in sums.iter_mut().zip(&row) {
            *s += f64::from(v);
        }
    }
    sums
}

crate::simd::dispatch_wide! {
    /// `out_i = max_m LeakyReLU(map(x_im))` times the mask (elements `first..`), and the
    /// neighbour `m` that gave each maximum.
    pub(crate) fn max_out(
        y: &[f32],
        chunk: Chunk<'_>,
        map: &NormMap,
        slope: f32,
        mask: Option<(&Mask, usize)>,
        out: &mut [f32],
        argmax: &mut [u16],
    ) {
        let d_out = map.scale.len();
        let y = Halves::new(y, d_out);
        for (r, (o, am)) in out
            .chunks_exact_mut(d_out)
            .zip(argmax.chunks_exact_mut(d_out))
            .enumerate()
        {
            o.fill(f32::NEG_INFINITY);
            let p = y.centre(r);
            for m in 0..chunk.k {
                let q = y.neighbour(chunk.neighbour(r, m));
                for c in 0..d_out {
                    let v = lrelu((p[c] + q[c]) * map.scale[c] + map.shift[c], slope);
                    if v > o[c] {
                        o[c] = v;
                        am[c] = m as u16;
                    }
                }
            }
        }
        if let Some((mask, first)) = mask {
            mask.apply(first, out);
        }
    }
}

/// The gradient at the norm's output of the edge that gave output `(r, c)`, its standardised
/// value, from the gradient at the layer's output.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn winner_grad(
    y: Halves<'_>,
    chunk: Chunk<'_>,
    map: &NormMap,
    argmax: &[u16],
    g_out: f32,
    factor: f32,
    slope: f32,
    r: usize,
    c: usize,
) -> (f32, f32) {
    let d_out = map.scale.len();
    let j = chunk.neighbour(r, argmax[r * d_out + c] as usize);
    let x = y.centre(r)[c] + y.neighbour(j)[c];
    let g_v = grad_at_map(g_out, x * map.scale[c] + map.shift[c], factor, slope);
    (g_v, map.standard(x, c))
}

/// The chunk's contributions to the batch sums `(g_beta, g_gamma)`.
pub(crate) fn grad_sums(
    y: &[f32],
    chunk: Chunk<'_>,
    map: &NormMap,
    argmax: &[u16],
    g_out: &[f32],
    slope: f32,
    mask: Option<(&Mask, usize)>,
) -> (Vec<f64>, Vec<f64>) {
    let d_out = map.scale.len();
    let y = Halves::new(y, d_out);
    let (mut gb, mut gg) = (vec![0f64; d_out], vec![0f64; d_out]);
    for (e, &g) in g_out.iter().enumerate() {
        let (r, c) = (e / d_out, e % d_out);
        let factor = mask.map_or(1.0, |(m, first)| m.value(first + e));
        let (g_v, x_hat) = winner_grad(y, chunk, map, argmax, g, factor, slope, r, c);
        gb[c] += f64::from(g_v);
        gg[c] += f64::from(g_v * x_hat);
    }
    (gb, gg)
}

/// The gradients of a chunk's parameters and input.
pub(crate) struct EdgeGrads<'a> {
    /// `[rows, F]`: the input gradient, when wanted.
    pub h: Option<&'a mut [f32]>,
    /// `[F, 2F']`: added to.
    pub w_cat: &'a mut [f32],
}

/// The backward pass of a chunk: every edge receives the norm's batch terms, the winning edge
/// of each output also its gradient.
#[allow(clippy::too_many_arguments)]
pub(crate) fn backward(
    h: &[f32],
    d_in: usize,
    y: &[f32],
    w_cat: &[f32],
    chunk: Chunk<'_>,
    map: &NormMap,
    grad: &NormGrad,
    argmax: &[u16],
    g_out: &[f32],
    slope: f32,
    mask: Option<(&Mask, usize)>,
    grads: EdgeGrads<'_>,
) {
    let d_out = map.scale.len();
    let rows = g_out.len() / d_out;
    let mut g_y = vec![0f32; rows * 2 * d_out];
    edge_input_grads(y, chunk, map, grad, argmax, g_out, slope, mask, &mut g_y);
    if let Some(g_h) = grads.h {
        matmul(
            g_h,
            Operand::new(&g_y, rows, 2 * d_out),
            Operand::transposed(w_cat, 2 * d_out, d_in),
            false,
        );
    }
    matmul(
        grads.w_cat,
        Operand::transposed(h, d_in, rows),
        Operand::new(&g_y, rows, 2 * d_out),
        true,
    );
}

crate::simd::dispatch_wide! {
    /// The gradients at `P | Q` of a chunk.
    fn edge_input_grads(
        y: &[f32],
        chunk: Chunk<'_>,
        map: &NormMap,
        grad: &NormGrad,
        argmax: &[u16],
        g_out: &[f32],
        slope: f32,
        mask: Option<(&Mask, usize)>,
        g_y: &mut [f32],
    ) {
        let d_out = map.scale.len();
        let (y, mut g_y) = (Halves::new(y, d_out), HalvesMut::new(g_y, d_out));
        let mut winner = vec![0f32; d_out];
        let mut g_edge = vec![0f32; d_out];
        for r in 0..g_out.len() / d_out {
            for (c, w) in winner.iter_mut().enumerate() {
                let e = r * d_out + c;
                let factor = mask.map_or(1.0, |(m, first)| m.value(first + e));
                *w = winner_grad(y, chunk, map, argmax, g_out[e], factor, slope, r, c).0;
            }
            for m in 0..chunk.k {
                let j = chunk.neighbour(r, m);
                let (p, q) = (y.centre(r), y.neighbour(j));
                for c in 0..d_out {
                    let x = p[c] + q[c];
                    let g_v = if argmax[r * d_out + c] as usize == m {
                        winner[c]
                    } else {
                        0.0
                    };
                    g_edge[c] = grad.input(g_v, map.standard(x, c), c);
                }
                for (o, &g) in g_y.centre(r).iter_mut().zip(&g_edge) {
                    *o += g;
                }
                for (o, &g) in g_y.neighbour(j).iter_mut().zip(&g_edge) {
                    *o += g;
                }
            }
        }
    }
}
