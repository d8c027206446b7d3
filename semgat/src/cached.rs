//! Cached comparisons on the host: one prepared query against many prepared vectors.
//!
//! With each vector's own terms computed once ([`Comparator::prepare`]), a pair costs the
//! cross term `a^T C_s b` for the S slices (`C = -(W + W^T)` with DIFF, `W` without), with
//! DIFF the term `W_diff |a - b|`, then the 16-16-1 head. Here the cross form is folded into
//! the query once (`u_s = a^T C_s`, `[S, V]`), and the database is laid out in blocks of
//! [`LANES`] vectors, coordinate-major, so that every multiply-add of a pair runs on a full
//! SIMD register of [`LANES`] pairs at once, head included. Scoring allocates nothing.

use crate::comparator::{Comparator, PreparedVectors};
use crate::host::to_host;
use crate::kernels::activation::exp_nonpositive;
use crate::{Error, Result};
use burn::prelude::*;

/// Vectors per block of the database layout: one AVX2 register of `f32` per coordinate.
const LANES: usize = 8;

/// One coordinate of a block's [`LANES`] vectors.
type Lane = [f32; LANES];

/// The largest slice count (S) the host kernel takes; the paper and SGPR use 16.
pub const MAX_SLICES: usize = 64;

/// `n` rounded up to whole lanes.
fn padded(n: usize) -> usize {
    n.div_ceil(LANES) * LANES
}

/// A comparator's weights on the host, laid out for the cached-comparison kernel
/// (see [`Comparator::to_host`]).
#[derive(Clone, Debug)]
pub struct HostComparator {
    /// V: the size of the graph vectors.
    vector_size: usize,
    /// S rounded up to lanes; the padding slices have zero weights everywhere.
    slices: usize,
    /// The hidden width rounded up to lanes; the padding units have zero weights.
    hidden: usize,
    /// `[V(i)][S / LANES][V(j)][LANES]`: the cross form `C[i, j, s]`, slices lane-minor.
    cross: Vec<Lane>,
    /// `[S / LANES][V][LANES]`: `W_diff[s, j]`, when the comparator has DIFF.
    difference: Option<Vec<Lane>>,
    /// `[H / LANES][S][LANES]`: the hidden layer's weights `W1[t, s]`, units lane-minor.
    hidden_weight: Vec<Lane>,
    /// `[H]`: the hidden layer's bias.
    hidden_bias: Vec<f32>,
    /// `[H]`: the output layer's weights.
    output_weight: Vec<f32>,
    /// The output layer's bias.
    output_bias: f32,
}

/// Prepared graph vectors on the host: each vector's own terms as the first of a pair (to
/// make queries of) and, in blocks of `LANES`, as the second of a pair (to score against).
#[derive(Clone, Debug)]
pub struct HostVectors {
    len: usize,
    vector_size: usize,
    slices: usize,
    /// `[len][V]`: the vectors.
    rows: Vec<f32>,
    /// `[len][S]`: own terms as the first of a pair (bias included).
    first: Vec<f32>,
    /// Per block of [`LANES`] vectors: V rows of coordinates, then S rows of own terms as
    /// the second of a pair; the last block is padded with zero vectors.
    blocks: Vec<Lane>,
}

/// One vector prepared as the first of its pairs, for scoring against [`HostVectors`].
#[derive(Clone, Debug)]
pub struct HostQuery {
    /// `[V]`: the vector.
    vector: Vec<f32>,
    /// `[S]`: its own terms as the first of a pair.
    first: Vec<f32>,
    /// `[S / LANES][V][LANES]`: `u[s, j] = sum_i a_i C[i, j, s]`.
    cross: Vec<Lane>,
}

impl HostVectors {
    /// Number of vectors.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether there are no vectors.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    fn block_len(&self) -> usize {
        self.vector_size + self.slices
    }
}

impl<B: Backend> PreparedVectors<B> {
    /// Copies the prepared vectors to the host, laid out for [`HostComparator`].
    ///
    /// # Errors
    /// [`Error::TensorRead`] when a tensor cannot be read back.
    pub fn to_host(&self) -> Result<HostVectors> {
        let [len, vector_size] = self.vectors.dims();
        let s = self.first.dims()[1];
        let slices = padded(s);
        let rows = to_host(self.vectors.clone())?;
        let pad_rows = |t: &Tensor<B, 2>| -> Result<Vec<f32>> {
            let raw = to_host(t.clone())?;
            let mut out = vec![0.0; len * slices];
            for (dst, src) in out.chunks_exact_mut(slices).zip(raw.chunks_exact(s)) {
                dst[..s].copy_from_slice(src);
            }
            Ok(out)
        };
        let first = pad_rows(&self.first)?;
        let second = pad_rows(&self.second)?;
        let block_len = vector_size + slices;
        let mut blocks = vec![[0.0; LANES]; len.div_ceil(LANES) * block_len];
        for (m, (row, own)) in rows
            .chunks_exact(vector_size)
            .zip(second.chunks_exact(slices))
            .enumerate()
        {
            let block = &mut blocks[(m / LANES) * block_len..][..block_len];
            for (lane, &x) in block.iter_mut().zip(row.iter().chain(own)) {
                lane[m % LANES] = x;
            }
        }
        Ok(HostVectors {
            len,
            vector_size,
            slices,
            rows,
            first,
            blocks,
        })
    }
}

impl<B: Backend> Comparator<B> {
    /// Prepares graph vectors for cached comparisons on the host ([`Comparator::prepare`],
    /// then [`PreparedVectors::to_host`]).
    ///
    /// # Errors
    /// [`Error::Input`] when a vector is not of the comparator's size;
    /// [`Error::TensorRead`] when a tensor cannot be read back.
    pub fn prepare_host(&self, vectors: &[Vec<f32>], device: &B::Device) -> Result<HostVectors> {
        self.prepare(self.stack(vectors, device)?).to_host()
    }

    /// Copies the weights to the host for fast cached comparisons on the CPU.
    ///
    /// ```
    /// use semgat::{ComparatorConfig, CpuBackend};
    /// let device = Default::default();
    /// let comparator = ComparatorConfig::paper().init::<CpuBackend>(&device);
    /// let db = comparator.prepare_host(&vec![vec![1.0; 32]; 3], &device).unwrap();
    /// let host = comparator.to_host().unwrap();
    /// let query = host.query(&db, 0).unwrap();
    /// let mut scores = [0.0; 3];
    /// host.score_into(&query, &db, &mut scores).unwrap();
    /// assert!(scores.iter().all(|&s| (s - scores[0]).abs() < 1e-6 && s > 0.0 && s < 1.0));
    /// ```
    ///
    /// # Errors
    /// [`Error::Input`] when S exceeds [`MAX_SLICES`];
    /// [`Error::TensorRead`] when a weight cannot be read back.
    pub fn to_host(&self) -> Result<HostComparator> {
        let [v, _, s] = self.weight_matrix.dims();
        let h = self.fully_connected_first.weight.dims()[1];
        if s > MAX_SLICES {
            return Err(Error::Input(format!(
                "the host comparator takes at most {MAX_SLICES} slices, not {s}"
            )));
        }
        let (slices, hidden) = (padded(s), padded(h));
        let w = to_host(self.weight_matrix.val())?; // [V(i), V(j), S]
        let w_at = |i: usize, j: usize, k: usize| w[(i * v + j) * s + k];
        let mut cross = vec![[0.0; LANES]; v * slices / LANES * v];
        for i in 0..v {
            for j in 0..v {
                for k in 0..s {
                    // (e1 - e2)^T W (e1 - e2) has the cross term -e1^T (W + W^T) e2.
                    let c = match self.difference_matrix {
                        Some(_) => -(w_at(i, j, k) + w_at(j, i, k)),
                        None => w_at(i, j, k),
                    };
                    cross[(i * slices / LANES + k / LANES) * v + j][k % LANES] = c;
                }
            }
        }
        let difference = match &self.difference_matrix {
            Some(wd) => Some(lane_minor(&to_host(wd.val())?, [s, v], [slices, v])),
            None => None,
        };
        // burn's Linear stores `[in, out]`; the kernel wants `[out, in]` with outputs lane-minor.
        let first_weight = to_host(self.fully_connected_first.weight.val().transpose())?;
        let mut hidden_bias = vec![0.0; hidden];
        if let Some(b) = &self.fully_connected_first.bias {
            hidden_bias[..h].copy_from_slice(&to_host(b.val())?);
        }
        let mut output_weight = vec![0.0; hidden];
        output_weight[..h].copy_from_slice(&to_host(self.scoring_layer.weight.val())?);
        let output_bias = match &self.scoring_layer.bias {
            Some(b) => to_host(b.val())?.first().copied().unwrap_or(0.0),
            None => 0.0,
        };
        Ok(HostComparator {
            vector_size: v,
            slices,
            hidden,
            cross,
            difference,
            hidden_weight: lane_minor(&first_weight, [h, s], [hidden, slices]),
            hidden_bias,
            output_weight,
            output_bias,
        })
    }
}

/// A row-major `[rows, cols]` matrix zero-padded to `[padded_rows, padded_cols]` and laid out
/// as `[padded_rows / LANES][padded_cols][LANES]` (rows lane-minor).
fn lane_minor(matrix: &[f32], [rows, cols]: [usize; 2], padded: [usize; 2]) -> Vec<Lane> {
    let mut out = vec![[0.0; LANES]; padded[0] / LANES * padded[1]];
    for r in 0..rows {
        for c in 0..cols {
            out[(r / LANES) * padded[1] + c][r % LANES] = matrix[r * cols + c];
        }
    }
    out
}

impl HostComparator {
    fn check(&self, vectors: &HostVectors) -> Result<()> {
        if (vectors.vector_size, vectors.slices) != (self.vector_size, self.slices) {
            return Err(Error::Input(format!(
                "vectors prepared for {}-d vectors and {} slices, the comparator has {} and {}",
                vectors.vector_size, vectors.slices, self.vector_size, self.slices
            )));
        }
        Ok(())
    }

    /// Prepares vector `index` of `vectors` as the first of its pairs.
    ///
    /// # Errors
    /// [`Error::Input`] when `index` is out of range or the vectors were prepared by a
    /// comparator of other sizes.
    pub fn query(&self, vectors: &HostVectors, index: usize) -> Result<HostQuery> {
        self.check(vectors)?;
        if index >= vectors.len {
            return Err(Error::Input(format!(
                "query {index} of {} vectors",
                vectors.len
            )));
        }
        let (v, s) = (self.vector_size, self.slices);
        let vector = vectors.rows[index * v..][..v].to_vec();
        let mut cross = vec![[0.0; LANES]; s / LANES * v];
        for (&a, row) in vector.iter().zip(self.cross.chunks_exact(s / LANES * v)) {
            for (u, c) in cross.iter_mut().zip(row) {
                for (u, &c) in u.iter_mut().zip(c) {
                    *u += a * c;
                }
            }
        }
        Ok(HostQuery {
            vector,
            first: vectors.first[index * s..][..s].to_vec(),
            cross,
        })
    }

    /// Scores `query` (first of each pair) against every vector of `db` (second) into `out`,
    /// one score per vector of `db`, without allocating.
    ///
    /// Agrees with [`Comparator::forward`] on the same pairs to float rounding: the DIFF
    /// quadratic form is expanded, so its terms grow with `|e|^2` (see `BENCHMARKS.md` for
    /// the measured bound).
    ///
    /// # Errors
    /// [`Error::Input`] when `out` is not as long as `db` or `db` was prepared by a
    /// comparator of other sizes.
    pub fn score_into(&self, query: &HostQuery, db: &HostVectors, out: &mut [f32]) -> Result<()> {
        self.check(db)?;
        if out.len() != db.len || query.vector.len() != self.vector_size {
            return Err(Error::Input(format!(
                "{} scores for {} vectors",
                out.len(),
                db.len
            )));
        }
        score_blocks(self, query, db, out);
        Ok(())
    }

    /// Scores every vector of `a` (first of the pair) against every vector of `b` (second),
    /// row-major `[a.len(), b.len()]`.
    ///
    /// # Errors
    /// As [`HostComparator::score_into`].
    pub fn score_matrix(&self, a: &HostVectors, b: &HostVectors) -> Result<Vec<f32>> {
        let mut out = vec![0.0; a.len * b.len];
        if b.len == 0 {
            return Ok(out);
        }
        for (i, row) in out.chunks_exact_mut(b.len).enumerate() {
            self.score_into(&self.query(a, i)?, b, row)?;
        }
        Ok(out)
    }
}

crate::simd::dispatch_wide! {
    /// Scores the query against every block of the database into `out`.
    fn score_blocks(net: &HostComparator, query: &HostQuery, db: &HostVectors, out: &mut [f32]) {
        let n = db.block_len();
        let count = db.blocks.len() / n.max(1);
        let block = |b: usize| &db.blocks[b * n..(b + 1) * n];
        let mut b = 0;
        while b < count {
            // Two blocks per pass share every weight broadcast; a last odd block goes alone.
            let scores: &mut [f32] = &mut out[b * LANES..((b + 2) * LANES).min(db.len)];
            if b + 1 < count {
                let s = match net.difference {
                    Some(_) => score_blocks_of::<true, 2, 4>(net, query, [block(b), block(b + 1)]),
                    None => score_blocks_of::<false, 2, 4>(net, query, [block(b), block(b + 1)]),
                };
                for (o, x) in scores.iter_mut().zip(s.iter().flatten()) {
                    *o = *x;
                }
                b += 2;
            } else {
                let s = match net.difference {
                    Some(_) => score_blocks_of::<true, 1, 8>(net, query, [block(b)]),
                    None => score_blocks_of::<false, 1, 8>(net, query, [block(b)]),
                };
                for (o, x) in scores.iter_mut().zip(s.iter().flatten()) {
                    *o = *x;
                }
                b += 1;
            }
        }
    }
}

/// All lanes `x`.
#[inline(always)]
fn splat(x: f32) -> Lane {
    [x; LANES]
}

/// `a + b`, lane by lane.
#[inline(always)]
fn add(mut a: Lane, b: Lane) -> Lane {
    for (x, y) in a.iter_mut().zip(b) {
        *x += y;
    }
    a
}

/// `a * b + c`, fused (one rounding), lane by lane.
#[inline(always)]
fn mul_add(a: Lane, b: Lane, mut c: Lane) -> Lane {
    for l in 0..LANES {
        c[l] = a[l].mul_add(b[l], c[l]);
    }
    c
}

/// `|a - b|`, lane by lane.
#[inline(always)]
fn abs_diff(mut a: Lane, b: Lane) -> Lane {
    for (x, y) in a.iter_mut().zip(b) {
        *x = (*x - y).abs();
    }
    a
}

/// `max(a, 0)`, lane by lane (zero for NaN).
#[inline(always)]
fn relu(mut a: Lane) -> Lane {
    for x in &mut a {
        *x = if *x > 0.0 { *x } else { 0.0 };
    }
    a
}

/// Scores the query against `NB` blocks of [`LANES`] vectors (lanes = vectors), `K` slices or
/// hidden units per pass (`NB * K` accumulators: 8 fit the 16 AVX2 registers).
///
/// Written with index loops, not `array::from_fn` or `map`: their closures, when the compiler
/// does not inline them, are compiled for the baseline tier and called from the wide one
/// (measured: half the speed).
#[inline(always)]
#[allow(clippy::needless_range_loop)]
fn score_blocks_of<const DIFF: bool, const NB: usize, const K: usize>(
    net: &HostComparator,
    query: &HostQuery,
    blocks: [&[Lane]; NB],
) -> [Lane; NB] {
    let v = net.vector_size;
    // Tensor network: z[s] = first(a) + second(b) + u_s . b (+ W_diff[s] . |a - b|), ReLU.
    let mut z = [[splat(0.0); NB]; MAX_SLICES];
    for s0 in (0..net.slices).step_by(K) {
        let (c, k0) = (s0 / LANES, s0 % LANES);
        let mut acc = [[splat(0.0); NB]; K];
        for k in 0..K {
            let first = splat(query.first[s0 + k]);
            for n in 0..NB {
                acc[k][n] = add(blocks[n][v + s0 + k], first);
            }
        }
        let cross = &query.cross[c * v..][..v];
        let difference = match &net.difference {
            Some(d) => &d[c * v..][..v],
            None => &[],
        };
        for j in 0..v {
            let mut b = [splat(0.0); NB];
            for n in 0..NB {
                b[n] = blocks[n][j];
            }
            for k in 0..K {
                let u = splat(cross[j][k0 + k]);
                for n in 0..NB {
                    acc[k][n] = mul_add(u, b[n], acc[k][n]);
                }
            }
            if DIFF && !difference.is_empty() {
                let a = splat(query.vector[j]);
                let mut d = [splat(0.0); NB];
                for n in 0..NB {
                    d[n] = abs_diff(a, b[n]);
                }
                for k in 0..K {
                    let w = splat(difference[j][k0 + k]);
                    for n in 0..NB {
                        acc[k][n] = mul_add(w, d[n], acc[k][n]);
                    }
                }
            }
        }
        for k in 0..K {
            for n in 0..NB {
                z[s0 + k][n] = relu(acc[k][n]);
            }
        }
    }
    // Head: Linear + ReLU, K hidden units per pass, folded into Linear to one logit.
    let mut logit = [splat(net.output_bias); NB];
    for t0 in (0..net.hidden).step_by(K) {
        let (c, k0) = (t0 / LANES, t0 % LANES);
        let weights = &net.hidden_weight[c * net.slices..][..net.slices];
        let mut acc = [[splat(0.0); NB]; K];
        for k in 0..K {
            acc[k] = [splat(net.hidden_bias[t0 + k]); NB];
        }
        for (w, zs) in weights.iter().zip(&z[..net.slices]) {
            for k in 0..K {
                let w = splat(w[k0 + k]);
                for n in 0..NB {
                    acc[k][n] = mul_add(w, zs[n], acc[k][n]);
                }
            }
        }
        for k in 0..K {
            let w = splat(net.output_weight[t0 + k]);
            for n in 0..NB {
                logit[n] = mul_add(w, relu(acc[k][n]), logit[n]);
            }
        }
    }
    let mut scores = [splat(0.0); NB];
    for n in 0..NB {
        for l in 0..LANES {
            scores[n][l] = sigmoid(logit[n][l]);
        }
    }
    scores
}

/// The logistic function, branch-free: `e = exp(-|x|)`, then `1 / (1 + e)` or `e / (1 + e)`.
#[inline(always)]
fn sigmoid(x: f32) -> f32 {
    let e = exp_nonpositive(-x.abs());
    let r = 1.0 / (1.0 + e);
    if x >= 0.0 { r } else { e * r }
}
