//! Batch normalisation followed by LeakyReLU (and dropout) in the fused kernels.
//!
//! Training normalises with the batch's statistics (mean and biased variance over every row
//! of the batch, as burn's `BatchNorm` does), inference with the running statistics; both
//! become one per-channel map `v = x * scale + shift`.

use super::activation::lrelu;
use super::par::{GRAPHS_PER_TASK, sum_in_order};
use crate::dropout::Mask;
use rayon::prelude::*;

/// A batch norm's map and the statistics it came from.
#[derive(Clone, Debug)]
pub(crate) struct NormMap {
    /// Per channel: `gamma / std`.
    pub scale: Vec<f32>,
    /// Per channel: `beta - mean * scale`.
    pub shift: Vec<f32>,
    /// Per channel: the mean subtracted.
    pub mean: Vec<f32>,
    /// Per channel: `1 / sqrt(var + eps)`.
    pub inv_std: Vec<f32>,
    /// Per channel: the variance (batch or running).
    pub var: Vec<f32>,
}

impl NormMap {
    /// The map of statistics `mean`, `var` with affine parameters `gamma`, `beta`.
    pub(crate) fn new(
        mean: Vec<f32>,
        var: Vec<f32>,
        gamma: &[f32],
        beta: &[f32],
        eps: f64,
    ) -> Self {
        let inv_std: Vec<f32> = var.iter().map(|v| 1.0 / (v + eps as f32).sqrt()).collect();
        let scale: Vec<f32> = gamma.iter().zip(&inv_std).map(|(g, s)| g * s).collect();
        let shift = beta
            .iter()
            .zip(&mean)
            .zip(&scale)
            .map(|((b, m), s)| b - m * s)
            .collect();
        NormMap {
            scale,
            shift,
            mean,
            inv_std,
            var,
        }
    }

    /// `(x - mean) / std` of channel `c`.
    #[inline(always)]
    pub(crate) fn standard(&self, x: f32, c: usize) -> f32 {
        (x - self.mean[c]) * self.inv_std[c]
    }
}

/// Mean and biased variance per channel over `count` values, from the per-task sums (in
/// task order) that `task_sums(centre, power)` gives of `x - centre` (`power` 1) or of its
/// square (`power` 2).
pub(crate) fn moments(
    width: usize,
    count: usize,
    task_sums: impl Fn(&[f32], u8) -> Vec<Vec<f64>>,
) -> (Vec<f32>, Vec<f32>) {
    let n = count.max(1) as f64;
    let average = |sums: Vec<Vec<f64>>| -> Vec<f32> {
        sum_in_order(sums, width)
            .iter()
            .map(|s| (s / n) as f32)
            .collect()
    };
    let mean = average(task_sums(&vec![0f32; width], 1));
    let var = average(task_sums(&mean, 2));
    (mean, var)
}

/// Per channel, the sum over `rows` (`[n, centre.len()]`) of `x - centre` (`power` 1) or of
/// its square (`power` 2), in float64.
pub(crate) fn row_sums(rows: &[f32], centre: &[f32], power: u8) -> Vec<f64> {
    let mut sums = vec![0f64; centre.len()];
    for row in rows.chunks_exact(centre.len().max(1)) {
        for ((s, &v), &m) in sums.iter_mut().zip(row).zip(centre) {
            let d = f64::from(v - m);
            *s += if power == 1 { d } else { d * d };
        }
    }
    sums
}

/// Mean and biased variance per channel of `rows` (`[n, width]`), summed per task of
/// `task_rows` rows in task order.
pub(crate) fn batch_moments(rows: &[f32], width: usize, task_rows: usize) -> (Vec<f32>, Vec<f32>) {
    let chunk = (task_rows * width).max(1);
    moments(width, rows.len() / width.max(1), |centre, power| {
        rows.par_chunks(chunk)
            .map(|part| row_sums(part, centre, power))
            .collect()
    })
}

/// `out = mask * lrelu(x * scale + shift)` for rows of `width` channels; element `e` of the
/// slice is element `first + e` of the mask.
#[inline(always)]
pub(crate) fn normalise(
    x: &[f32],
    map: &NormMap,
    slope: f32,
    mask: Option<(&Mask, usize)>,
    out: &mut [f32],
) {
    map_rows(x, &map.scale, &map.shift, slope, out);
    if let Some((mask, first)) = mask {
        mask.apply(first, out);
    }
}

crate::simd::dispatch_wide! {
    /// `out = lrelu(x * scale + shift)` for rows of `scale.len()` channels.
    fn map_rows(x: &[f32], scale: &[f32], shift: &[f32], slope: f32, out: &mut [f32]) {
        let width = scale.len();
        for (xr, or) in x.chunks_exact(width).zip(out.chunks_exact_mut(width)) {
            for (((o, &x), &a), &b) in or.iter_mut().zip(xr).zip(scale).zip(shift) {
                *o = lrelu(x * a + b, slope);
            }
        }
    }
}

/// The gradient at the map's output `v` from the gradient at the layer's output, for one
/// element: through the dropout factor and the LeakyReLU.
#[inline(always)]
pub(crate) fn grad_at_map(g_out: f32, v: f32, factor: f32, slope: f32) -> f32 {
    let g = g_out * factor;
    if v >= 0.0 { g } else { g * slope }
}

/// What the input gradient of a batch norm needs from the whole batch, per channel.
#[derive(Clone, Debug)]
pub(crate) struct NormGrad {
    /// `gamma / std`.
    pub coef: Vec<f32>,
    /// Mean over the batch of the gradient at `v`.
    pub mean_g: Vec<f32>,
    /// Mean over the batch of the gradient at `v` times the standardised input.
    pub mean_gx: Vec<f32>,
}

impl NormGrad {
    /// From the batch sums of `g_v` (`= g_beta`) and `g_v * x_hat` (`= g_gamma`) over `count`
    /// normalised values.
    pub(crate) fn new(
        map: &NormMap,
        gamma: &[f32],
        g_beta: &[f64],
        g_gamma: &[f64],
        count: usize,
    ) -> Self {
        let n = count.max(1) as f64;
        NormGrad {
            coef: gamma.iter().zip(&map.inv_std).map(|(g, s)| g * s).collect(),
            mean_g: g_beta.iter().map(|s| (s / n) as f32).collect(),
            mean_gx: g_gamma.iter().map(|s| (s / n) as f32).collect(),
        }
    }

    /// The gradient at the norm's input `x` of channel `c` with gradient `g_v` at its output.
    #[inline(always)]
    pub(crate) fn input(&self, g_v: f32, x_hat: f32, c: usize) -> f32 {
        self.coef[c] * (g_v - self.mean_g[c] - x_hat * self.mean_gx[c])
    }
}

/// The gradient at the map's output `v` of a row (`g_v`), from the row's input `x` and the
/// gradient at the layer's output; `factors` receives the row's mask factors (elements
/// `first..` of the mask) when there is one.
#[inline(always)]
fn row_grad_at_map(
    x: &[f32],
    g_out: &[f32],
    map: &NormMap,
    slope: f32,
    mask: Option<(&Mask, usize)>,
    factors: &mut [f32],
    g_v: &mut [f32],
) {
    match mask {
        Some((mask, first)) => {
            for (c, f) in factors.iter_mut().enumerate() {
                *f = mask.value(first + c);
            }
        }
        None => factors.fill(1.0),
    }
    for c in 0..map.scale.len() {
        let v = x[c] * map.scale[c] + map.shift[c];
        g_v[c] = grad_at_map(g_out[c], v, factors[c], slope);
    }
}

crate::simd::dispatch_wide! {
    /// The batch sums `(g_beta, g_gamma)` of the rows of one task (elements `first..` of the
    /// mask).
    pub(crate) fn task_grad_sums(
        x: &[f32],
        g_out: &[f32],
        map: &NormMap,
        slope: f32,
        mask: Option<(&Mask, usize)>,
    ) -> (Vec<f64>, Vec<f64>) {
        let width = map.scale.len();
        let (mut gb, mut gg) = (vec![0f64; width], vec![0f64; width]);
        let (mut factors, mut g_v) = (vec![0f32; width], vec![0f32; width]);
        for (r, (xr, gr)) in x
            .chunks_exact(width)
            .zip(g_out.chunks_exact(width))
            .enumerate()
        {
            let mask = mask.map(|(m, first)| (m, first + r * width));
            row_grad_at_map(xr, gr, map, slope, mask, &mut factors, &mut g_v);
            for c in 0..width {
                gb[c] += f64::from(g_v[c]);
                gg[c] += f64::from(g_v[c] * map.standard(xr[c], c));
            }
        }
        (gb, gg)
    }
}

/// The batch sums `(g_beta, g_gamma)` of a row-wise batch norm followed by LeakyReLU and the
/// mask, from its input `x` and the gradient at the layer's output.
pub(crate) fn row_grad_sums(
    x: &[f32],
    g_out: &[f32],
    map: &NormMap,
    slope: f32,
    mask: Option<&Mask>,
    task_rows: usize,
) -> (Vec<f64>, Vec<f64>) {
    let width = map.scale.len();
    let chunk = (task_rows * width).max(1);
    let parts: Vec<(Vec<f64>, Vec<f64>)> = x
        .par_chunks(chunk)
        .zip(g_out.par_chunks(chunk))
        .enumerate()
        .map(|(task, (x, g))| task_grad_sums(x, g, map, slope, mask.map(|m| (m, task * chunk))))
        .collect();
    let (gb, gg): (Vec<_>, Vec<_>) = parts.into_iter().unzip();
    (sum_in_order(gb, width), sum_in_order(gg, width))
}

crate::simd::dispatch_wide! {
    /// The input gradient of a row-wise batch norm followed by LeakyReLU and the mask, for
    /// the rows `x` (elements `first..` of the mask).
    pub(crate) fn row_input_grad(
        x: &[f32],
        g_out: &[f32],
        map: &NormMap,
        grad: &NormGrad,
        slope: f32,
        mask: Option<(&Mask, usize)>,
        g_x: &mut [f32],
    ) {
        let width = map.scale.len();
        let (mut factors, mut g_v) = (vec![0f32; width], vec![0f32; width]);
        for (r, ((xr, gr), o)) in x
            .chunks_exact(width)
            .zip(g_out.chunks_exact(width))
            .zip(g_x.chunks_exact_mut(width))
            .enumerate()
        {
            let mask = mask.map(|(m, first)| (m, first + r * width));
            row_grad_at_map(xr, gr, map, slope, mask, &mut factors, &mut g_v);
            for c in 0..width {
                o[c] = grad.input(g_v[c], map.standard(xr[c], c), c);
            }
        }
    }
}

/// Rows per task for `nodes`-node graphs.
pub(crate) fn task_rows(nodes: usize) -> usize {
    GRAPHS_PER_TASK * nodes.max(1)
}
