//! Fused inference kernels on the host.
//!
//! burn's CPU backend pays about a microsecond and a full pass over memory per tensor op, and
//! the k-fold neighbour work of a graph layer is several such ops on `[rows, k, F']`. In
//! inference (no autodiff) the layers therefore run their per-edge work here, one pass per
//! node with the node's neighbours in cache, after one burn matmul has projected every node.
//! The tensor-op path computes the same function and is the one used for training; a test
//! checks that both agree.

use crate::knn::Neighbours;
use burn::prelude::*;

/// Defines `$name`, which runs `$body` compiled for AVX2 when the CPU has it (wider vectors
/// only: Rust does not contract `a * b + c` into FMA, so the results are the same bits).
macro_rules! dispatch_wide {
    ($(#[$meta:meta])* $vis:vis fn $name:ident($($arg:ident: $ty:ty),* $(,)?) -> $ret:ty => $body:ident) => {
        $(#[$meta])*
        $vis fn $name($($arg: $ty),*) -> $ret {
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx2")]
                fn wide($($arg: $ty),*) -> $ret {
                    $body($($arg),*)
                }
                if std::arch::is_x86_feature_detected!("avx2") {
                    // SAFETY: the CPU supports AVX2, checked just above.
                    return unsafe { wide($($arg),*) };
                }
            }
            $body($($arg),*)
        }
    };
}
pub(crate) use dispatch_wide;

/// The values of a float tensor on the host, as `f32`.
pub(crate) fn to_host<B: Backend, const D: usize>(t: Tensor<B, D>) -> Vec<f32> {
    t.into_data()
        .convert::<f32>()
        .into_vec()
        .unwrap_or_default()
}

/// `values` as a `[rows, cols]` tensor.
pub(crate) fn from_host<B: Backend>(
    values: Vec<f32>,
    rows: usize,
    cols: usize,
    device: &B::Device,
) -> Tensor<B, 2> {
    Tensor::from_data(TensorData::new(values, [rows, cols]), device)
}

#[inline(always)]
fn lrelu(x: f32, slope: f32) -> f32 {
    if x >= 0.0 { x } else { x * slope }
}

/// `e^x` for `x <= 0` (softmax after subtracting the maximum), to about 1e-7 relative:
/// Cody-Waite reduction and Cephes' polynomial, branch-free so that loops vectorise.
#[inline(always)]
pub(crate) fn exp_nonpositive(x: f32) -> f32 {
    const LOG2E: f32 = std::f32::consts::LOG2_E;
    const C1: f32 = 0.693_359_4;
    const C2: f32 = -2.121_944_4e-4;
    // Adding and subtracting 1.5 * 2^23 rounds to the nearest integer without SSE4.1.
    const MAGIC: f32 = 12_582_912.0;
    let x = x.max(-87.0);
    let n = (x * LOG2E + MAGIC) - MAGIC;
    let r = x - n * C1 - n * C2;
    let p = ((((1.987_569_1e-4 * r + 1.398_199_9e-3) * r + 8.333_452e-3) * r + 4.166_579_6e-2) * r
        + 1.666_666_5e-1)
        * r
        + 0.5;
    let e = 1.0 + r + r * r * p;
    e * f32::from_bits(((n as i32 + 127) as u32) << 23)
}

/// In-place softmax of `k` rows of `width` values over the rows (per column).
#[inline(always)]
fn softmax_columns(values: &mut [f32], k: usize, width: usize, max: &mut [f32], sum: &mut [f32]) {
    max.fill(f32::NEG_INFINITY);
    for row in values.chunks_exact(width).take(k) {
        for (m, &v) in max.iter_mut().zip(row) {
            *m = m.max(v);
        }
    }
    sum.fill(0.0);
    for row in values.chunks_exact_mut(width).take(k) {
        for ((v, &m), s) in row.iter_mut().zip(max.iter()).zip(sum.iter_mut()) {
            *v = exp_nonpositive(*v - m);
            *s += *v;
        }
    }
    for s in sum.iter_mut() {
        *s = 1.0 / *s;
    }
    for row in values.chunks_exact_mut(width).take(k) {
        for (v, &s) in row.iter_mut().zip(sum.iter()) {
            *v *= s;
        }
    }
}

/// A per-channel affine map (inference batch norm) followed by LeakyReLU.
pub(crate) struct Affine<'a> {
    pub scale: &'a [f32],
    pub shift: &'a [f32],
    pub slope: f32,
}

dispatch_wide! {
    /// The GAT layer's attention and aggregation, its LeakyReLU, then `norm`.
    ///
    /// `y` is `[rows, 2F' + 2H]`: per node its centre projection P, neighbour projection Q
    /// (both with their columns in head-minor order, `t * H + z` for channel t of head z),
    /// and the attention scores of both (`P A`, `Q A`). Output `[rows, F']` in the layer's
    /// channel order.
    pub(crate) fn gat_aggregate(
        y: &[f32],
        rows: usize,
        heads: usize,
        head_channels: usize,
        neighbours: &Neighbours,
        norm: &Affine<'_>,
    ) -> Vec<f32> => gat_aggregate_body
}

#[inline(always)]
fn gat_aggregate_body(
    y: &[f32],
    rows: usize,
    heads: usize,
    head_channels: usize,
    neighbours: &Neighbours,
    norm: &Affine<'_>,
) -> Vec<f32> {
    let d_out = heads * head_channels;
    let stride = 2 * d_out + 2 * heads;
    let k = neighbours.k;
    let mut out = vec![0f32; rows * d_out];
    let mut alpha = vec![0f32; k * heads];
    let mut acc = vec![0f32; d_out];
    let (mut col_max, mut col_sum) = (vec![0f32; heads], vec![0f32; heads]);
    for (r, out_row) in out.chunks_exact_mut(d_out).enumerate() {
        let yr = &y[r * stride..(r + 1) * stride];
        let score_p = &yr[2 * d_out..2 * d_out + heads];
        let nbrs = &neighbours.indices[r * k..(r + 1) * k];
        for (a, &j) in alpha.chunks_exact_mut(heads).zip(nbrs) {
            let j = j as usize;
            let score_q = &y[j * stride + 2 * d_out + heads..j * stride + stride];
            for ((a, &sp), &sq) in a.iter_mut().zip(score_p).zip(score_q) {
                *a = lrelu(sp + sq, norm.slope);
            }
        }
        // Softmax over the k neighbours, per head.
        softmax_columns(&mut alpha, k, heads, &mut col_max, &mut col_sum);
        // The weights sum to one: sum_j alpha_j (P_i + Q_j) = P_i + sum_j alpha_j Q_j.
        // P and Q arrive channel-major within heads (column t * heads + z is channel t of
        // head z), so each head's weight multiplies a contiguous run of heads.
        acc.copy_from_slice(&yr[..d_out]);
        for (a, &j) in alpha.chunks_exact(heads).zip(nbrs) {
            let j = j as usize;
            let q = &y[j * stride + d_out..j * stride + 2 * d_out];
            for (acc_t, q_t) in acc.chunks_exact_mut(heads).zip(q.chunks_exact(heads)) {
                for ((o, &w), &v) in acc_t.iter_mut().zip(a).zip(q_t) {
                    *o += w * v;
                }
            }
        }
        for (t, acc_t) in acc.chunks_exact(heads).enumerate() {
            for (z, &v) in acc_t.iter().enumerate() {
                let c = z * head_channels + t;
                let x = lrelu(v, norm.slope);
                out_row[c] = lrelu(x * norm.scale[c] + norm.shift[c], norm.slope);
            }
        }
    }
    out
}

dispatch_wide! {
    /// The EdgeConv layer's normalisation, LeakyReLU and max over the neighbours.
    ///
    /// `y` is `[rows, 2F']`: per node its centre projection P and neighbour projection Q; the
    /// edge value is `P_i + Q_j`. Output `[rows, F']`.
    pub(crate) fn edge_max(
        y: &[f32],
        rows: usize,
        d_out: usize,
        neighbours: &Neighbours,
        norm: &Affine<'_>,
    ) -> Vec<f32> => edge_max_body
}

#[inline(always)]
fn edge_max_body(
    y: &[f32],
    rows: usize,
    d_out: usize,
    neighbours: &Neighbours,
    norm: &Affine<'_>,
) -> Vec<f32> {
    let stride = 2 * d_out;
    let k = neighbours.k;
    let mut out = vec![f32::NEG_INFINITY; rows * d_out];
    for (r, out_row) in out.chunks_exact_mut(d_out).enumerate() {
        let p = &y[r * stride..r * stride + d_out];
        for &j in &neighbours.indices[r * k..(r + 1) * k] {
            let q = &y[j as usize * stride + d_out..(j as usize + 1) * stride];
            for c in 0..d_out {
                let v = lrelu((p[c] + q[c]) * norm.scale[c] + norm.shift[c], norm.slope);
                out_row[c] = out_row[c].max(v);
            }
        }
    }
    out
}

dispatch_wide! {
    /// Scaled dot-product attention of every graph and head, from packed `[q | k | v]` rows.
    ///
    /// `qkv` is `[batch * nodes, 3E]`; output `[batch * nodes, E]` (heads concatenated),
    /// before the output projection.
    pub(crate) fn attention_core(
        qkv: &[f32],
        batch: usize,
        nodes: usize,
        e: usize,
        heads: usize,
    ) -> Vec<f32> => attention_core_body
}

#[inline(always)]
fn attention_core_body(
    qkv: &[f32],
    batch: usize,
    nodes: usize,
    e: usize,
    heads: usize,
) -> Vec<f32> {
    let dh = e / heads;
    let n = nodes;
    let scale = 1.0 / (dh as f32).sqrt();
    let stride = 3 * e;
    let mut out = vec![0f32; batch * n * e];
    // Per graph and head, node-minor layouts so that every inner loop runs over the nodes i:
    // queries^T [dh, n], scores^T [n (key j), n (query i)], context^T [dh, n].
    let mut queries_t = vec![0f32; dh * n];
    let mut scores_t = vec![0f32; n * n];
    let mut context_t = vec![0f32; dh * n];
    let (mut col_max, mut col_sum) = (vec![0f32; n], vec![0f32; n]);
    for b in 0..batch {
        let g = &qkv[b * n * stride..(b + 1) * n * stride];
        for h in 0..heads {
            for (i, row) in g.chunks_exact(stride).enumerate() {
                for d in 0..dh {
                    queries_t[d * n + i] = row[h * dh + d] * scale;
                }
            }
            // scores^T[j][i] = q_i . k_j / sqrt(dh)
            for (j, row) in g.chunks_exact(stride).enumerate() {
                let key = &row[e + h * dh..e + (h + 1) * dh];
                let st = &mut scores_t[j * n..(j + 1) * n];
                st.fill(0.0);
                for (d, &kd) in key.iter().enumerate() {
                    for (s, &q) in st.iter_mut().zip(&queries_t[d * n..(d + 1) * n]) {
                        *s += q * kd;
                    }
                }
            }
            // Softmax over the keys j, for every query i.
            softmax_columns(&mut scores_t, n, n, &mut col_max, &mut col_sum);
            // context^T[d][i] = sum_j v_j[d] * alpha[i][j]
            context_t.fill(0.0);
            for (j, row) in g.chunks_exact(stride).enumerate() {
                let value = &row[2 * e + h * dh..2 * e + (h + 1) * dh];
                let st = &scores_t[j * n..(j + 1) * n];
                for (d, &vd) in value.iter().enumerate() {
                    for (c, &a) in context_t[d * n..(d + 1) * n].iter_mut().zip(st) {
                        *c += a * vd;
                    }
                }
            }
            for i in 0..n {
                let o = &mut out[(b * n + i) * e + h * dh..(b * n + i) * e + (h + 1) * dh];
                for (d, o) in o.iter_mut().enumerate() {
                    *o = context_t[d * n + i];
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_exp_matches_std_to_a_few_ulps() {
        let mut worst = 0f32;
        for i in 0..=200_000 {
            let x = -(i as f32) * 87.0 / 200_000.0;
            let (got, want) = (exp_nonpositive(x), x.exp());
            worst = worst.max((got - want).abs() / want);
        }
        assert!(worst < 5e-7, "relative error {worst}");
        assert_eq!(exp_nonpositive(0.0), 1.0);
        assert!(exp_nonpositive(-1e30) >= 0.0 && exp_nonpositive(-1e30) < 1e-37);
    }
}
