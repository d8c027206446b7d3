//! Host-side helpers of the kernels: reading tensors, the AVX2 dispatch, a vectorisable
//! exponential and softmax.

use crate::{Error, Result};
use burn::prelude::*;

/// Defines `$name`, which runs `$body` compiled for AVX-512 or AVX2 when the CPU has them
/// (wider vectors only: Rust does not contract `a * b + c` into FMA nor reorder sums, so the
/// results are the same bits on every path).
///
/// With `=> $body::<by_heads($heads)>` the body is a kernel generic over a constant head
/// count `H`, called as `$body::<8>` or `$body::<16>` for those counts (so that the per-head
/// loops compile to whole vectors: with a count known only at run time the compiler
/// vectorises for long runs and leaves 8 or 16 heads to a 4-lane remainder loop) and as
/// `$body::<0>` (the count read at run time) otherwise. The same arithmetic either way.
macro_rules! dispatch_wide {
    ($(#[$meta:meta])* $vis:vis fn $name:ident($($arg:ident: $ty:ty),* $(,)?) $(-> $ret:ty)?
        => $body:ident $(::<by_heads($heads:expr)>)?) => {
        $(#[$meta])*
        #[allow(clippy::too_many_arguments)]
        $vis fn $name($($arg: $ty),*) $(-> $ret)? {
            #[inline(always)]
            #[allow(clippy::too_many_arguments)]
            fn body($($arg: $ty),*) $(-> $ret)? {
                $crate::host::dispatch_wide!(@call $body $(by_heads($heads))? ($($arg),*))
            }
            #[cfg(target_arch = "x86_64")]
            {
                $crate::host::dispatch_wide!(@tier "avx512f", ($($arg: $ty),*) $(-> $ret)?);
                $crate::host::dispatch_wide!(@tier "avx2", ($($arg: $ty),*) $(-> $ret)?);
            }
            body($($arg),*)
        }
    };
    // `body` compiled for `$feature`, run and returned when the CPU has it.
    (@tier $feature:tt, ($($arg:ident: $ty:ty),*) $(-> $ret:ty)?) => {{
        #[target_feature(enable = $feature)]
        #[allow(clippy::too_many_arguments)]
        fn wide($($arg: $ty),*) $(-> $ret)? {
            body($($arg),*)
        }
        if std::arch::is_x86_feature_detected!($feature) {
            // SAFETY: the CPU supports `$feature`, checked just above.
            return unsafe { wide($($arg),*) };
        }
    }};
    (@call $body:ident ($($arg:ident),*)) => {
        $body($($arg),*)
    };
    (@call $body:ident by_heads($heads:expr) ($($arg:ident),*)) => {
        match $heads {
            8 => $body::<8>($($arg),*),
            16 => $body::<16>($($arg),*),
            _ => $body::<0>($($arg),*),
        }
    };
}
pub(crate) use dispatch_wide;

/// The values of a float tensor on the host, as `f32`.
///
/// # Errors
/// [`Error::TensorRead`] when the backend cannot read the tensor or its values are not
/// floats.
pub(crate) fn to_host<B: Backend, const D: usize>(t: Tensor<B, D>) -> Result<Vec<f32>> {
    // burn-ndarray hands a tensor's buffer over only when nothing else holds it, and copies a
    // shared one element by element with an index per element (a twentieth of an encoding,
    // for a batch's inputs). Times one is a fresh tensor with the same bits, made in one pass.
    t.mul_scalar(1.0)
        .try_into_data()
        .map_err(|e| Error::TensorRead(format!("{e:?}")))?
        .convert::<f32>()
        .into_vec()
        .map_err(|e| Error::TensorRead(format!("{e:?}")))
}

/// LeakyReLU.
#[inline(always)]
pub(crate) fn lrelu(x: f32, slope: f32) -> f32 {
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
    let shifted = x * LOG2E + MAGIC;
    let n = shifted - MAGIC;
    let r = x - n * C1 - n * C2;
    let p = ((((1.987_569_1e-4 * r + 1.398_199_9e-3) * r + 8.333_452e-3) * r + 4.166_579_6e-2) * r
        + 1.666_666_5e-1)
        * r
        + 0.5;
    let e = 1.0 + r + r * r * p;
    // `shifted` is `MAGIC + n` with the integer `n` in its low mantissa bits, so the
    // difference of the bit patterns is `n` (a float-to-int cast would saturate, one element
    // at a time).
    let n_int = shifted.to_bits().wrapping_sub(MAGIC.to_bits()) as i32;
    e * f32::from_bits(((n_int + 127) as u32) << 23)
}

/// In-place softmax of `k` rows of `width` values over the rows (per column).
///
/// The columns go in blocks of 16, then one of 8, then one at a time, each block's values in
/// fixed-size arrays, so that they compile to whole vectors whatever `width` is (on slices,
/// a width known only at run time left short rows to remainder loops and a block of 8 was
/// unrolled to scalar operations). Every column is computed alone, so the blocking does not
/// change a bit.
#[inline(always)]
pub(crate) fn softmax_columns(values: &mut [f32], k: usize, width: usize) {
    let mut start = 0;
    while width - start >= 16 {
        softmax_block::<16>(values, k, width, start);
        start += 16;
    }
    if width - start >= 8 {
        softmax_block::<8>(values, k, width, start);
        start += 8;
    }
    for column in start..width {
        softmax_block::<1>(values, k, width, column);
    }
}

/// [`softmax_columns`] on the columns `start..start + W`.
#[inline(always)]
fn softmax_block<const W: usize>(values: &mut [f32], k: usize, width: usize, start: usize) {
    let mut max = [f32::NEG_INFINITY; W];
    for r in 0..k {
        let row = block_of::<W>(values, r * width + start);
        for l in 0..W {
            max[l] = max[l].max(row[l]);
        }
    }
    let mut sum = [0f32; W];
    for r in 0..k {
        let row = block_of::<W>(values, r * width + start);
        for l in 0..W {
            row[l] = exp_nonpositive(row[l] - max[l]);
            sum[l] += row[l];
        }
    }
    for s in &mut sum {
        *s = 1.0 / *s;
    }
    for r in 0..k {
        let row = block_of::<W>(values, r * width + start);
        for l in 0..W {
            row[l] *= sum[l];
        }
    }
}

/// The `W` values of `values` from `at`, as an array.
#[inline(always)]
fn block_of<const W: usize>(values: &mut [f32], at: usize) -> &mut [f32; W] {
    (&mut values[at..at + W])
        .try_into()
        .expect("a slice of W values is an array of W")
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

    #[test]
    fn blocked_softmax_has_the_bits_of_one_column_at_a_time() {
        let (k, mut state) = (10, 1u32);
        for width in [1, 7, 8, 9, 16, 24, 25, 50] {
            let values: Vec<f32> = (0..k * width)
                .map(|_| {
                    state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
                    (state >> 8) as f32 / (1 << 20) as f32 - 8.0
                })
                .collect();
            let mut blocked = values.clone();
            softmax_columns(&mut blocked, k, width);
            for col in 0..width {
                let column: Vec<f32> = (0..k).map(|r| values[r * width + col]).collect();
                let m = column.iter().fold(f32::NEG_INFINITY, |m, &v| m.max(v));
                let e: Vec<f32> = column.iter().map(|&v| exp_nonpositive(v - m)).collect();
                let inv = 1.0 / e.iter().fold(0f32, |s, &v| s + v);
                for (r, &e) in e.iter().enumerate() {
                    assert_eq!(blocked[r * width + col].to_bits(), (e * inv).to_bits());
                }
            }
        }
    }
}
