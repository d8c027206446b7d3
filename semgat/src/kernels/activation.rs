//! The kernels' elementwise functions: LeakyReLU, a vectorisable exponential and a softmax
//! over columns.

/// The negative slope of every LeakyReLU of the networks (the paper's 0.2).
pub(crate) const SLOPE: f64 = 0.2;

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
