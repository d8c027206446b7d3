//! Single-threaded f32 matrix products on strided slices (the `gemm` crate's kernels).
//!
//! The fused kernels run one product per chunk of graphs inside rayon tasks, so every product
//! stays on its calling thread (`Parallelism::None`): its result depends on the shapes and
//! the CPU only, never on the thread count. `gemm` needs no blocking to stay on one thread and
//! no packing of both operands on every call, which matrixmultiply did for the small and
//! skinny shapes of these layers (50 x 12 x 50 attention heads, `h^T g` weight gradients;
//! BENCHMARKS.md has the measured difference).

/// A matrix operand of a product: `rows x cols` as it enters the product.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Operand<'a> {
    data: &'a [f32],
    rows: usize,
    cols: usize,
    row_stride: usize,
    col_stride: usize,
}

impl<'a> Operand<'a> {
    /// Element `(i, j)` of the `rows x cols` operand is `data[i * row_stride + j * col_stride]`.
    pub(crate) fn strided(
        data: &'a [f32],
        (rows, cols): (usize, usize),
        row_stride: usize,
        col_stride: usize,
    ) -> Self {
        let last = (rows.max(1) - 1) * row_stride + (cols.max(1) - 1) * col_stride;
        assert!(
            rows == 0 || cols == 0 || last < data.len(),
            "operand shorter than its shape"
        );
        Operand {
            data,
            rows,
            cols,
            row_stride,
            col_stride,
        }
    }

    /// `data` holds the `rows x cols` matrix row-major.
    pub(crate) fn new(data: &'a [f32], rows: usize, cols: usize) -> Self {
        Self::strided(data, (rows, cols), cols, 1)
    }

    /// `data` holds the transpose (`cols x rows`, row-major) of the `rows x cols` operand.
    pub(crate) fn transposed(data: &'a [f32], rows: usize, cols: usize) -> Self {
        Self::strided(data, (rows, cols), 1, rows)
    }
}

/// `out = a b`, or `out += a b` when `accumulate`; `out` is `a.rows x b.cols`, row-major.
pub(crate) fn matmul(out: &mut [f32], a: Operand<'_>, b: Operand<'_>, accumulate: bool) {
    let n = b.cols;
    matmul_strided(out, n, a, b, 1.0, accumulate);
}

/// `out = alpha a b`, or `out += alpha a b` when `accumulate`; row `i` of the
/// `a.rows x b.cols` product starts at `out[i * out_stride]`.
pub(crate) fn matmul_strided(
    out: &mut [f32],
    out_stride: usize,
    a: Operand<'_>,
    b: Operand<'_>,
    alpha: f32,
    accumulate: bool,
) {
    let (m, k, n) = (a.rows, a.cols, b.cols);
    assert_eq!(b.rows, k, "inner dimensions of a product");
    if m == 0 || n == 0 {
        return;
    }
    assert!(
        n <= out_stride && out.len() >= (m - 1) * out_stride + n,
        "product output too short"
    );
    if k == 0 {
        if !accumulate {
            for row in out.chunks_mut(out_stride).take(m) {
                row[..n].fill(0.0);
            }
        }
        return;
    }
    // SAFETY: the operands address rows 0..m / 0..k and columns 0..k / 0..n of their
    // slices (their last elements were checked in `Operand::strided`), and `out` holds m
    // rows of stride out_stride with n columns each (checked above). `out` is written
    // without being read unless `accumulate`.
    unsafe {
        gemm::gemm(
            m,
            n,
            k,
            out.as_mut_ptr(),
            1,
            out_stride as isize,
            accumulate,
            a.data.as_ptr(),
            a.col_stride as isize,
            a.row_stride as isize,
            b.data.as_ptr(),
            b.col_stride as isize,
            b.row_stride as isize,
            1.0,
            alpha,
            false,
            false,
            false,
            gemm::Parallelism::None,
        );
    }
}

/// Adds `bias` to every row of `rows` (`[n, bias.len()]`).
pub(crate) fn add_bias(rows: &mut [f32], bias: &[f32]) {
    for row in rows.chunks_exact_mut(bias.len()) {
        for (v, b) in row.iter_mut().zip(bias) {
            *v += b;
        }
    }
}

/// Adds the column sums of `rows` (`[n, acc.len()]`) to `acc`.
pub(crate) fn add_column_sums(acc: &mut [f32], rows: &[f32]) {
    for row in rows.chunks_exact(acc.len()) {
        for (a, v) in acc.iter_mut().zip(row) {
            *a += v;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn naive(a: &[f32], b: &[f32], m: usize, k: usize, n: usize) -> Vec<f32> {
        let mut c = vec![0f32; m * n];
        for i in 0..m {
            for j in 0..n {
                c[i * n + j] = (0..k).map(|l| a[i * k + l] * b[l * n + j]).sum();
            }
        }
        c
    }

    fn values(len: usize, seed: u32) -> Vec<f32> {
        (0..len)
            .map(|i| ((i as u32).wrapping_mul(2_654_435_761) ^ seed) as f32 / u32::MAX as f32 - 0.5)
            .collect()
    }

    #[test]
    fn products_match_the_naive_product() {
        // Small, skinny and large shapes.
        for (m, k, n) in [(3, 4, 5), (200, 96, 288), (64, 9000, 40), (1, 1, 1)] {
            let (a, b) = (values(m * k, 1), values(k * n, 2));
            let want = naive(&a, &b, m, k, n);
            let mut got = vec![0f32; m * n];
            matmul(
                &mut got,
                Operand::new(&a, m, k),
                Operand::new(&b, k, n),
                false,
            );
            let worst = got
                .iter()
                .zip(&want)
                .map(|(g, w)| (g - w).abs())
                .fold(0.0, f32::max);
            assert!(worst < 1e-3 * (k as f32).sqrt(), "{m}x{k}x{n}: {worst}");
        }
    }

    #[test]
    fn transposed_operands_and_accumulation() {
        let (m, k, n) = (7, 5, 3);
        let (a, b) = (values(m * k, 3), values(k * n, 4));
        // a^T stored as [k, m], b^T stored as [n, k].
        let at: Vec<f32> = (0..k * m).map(|i| a[(i % m) * k + i / m]).collect();
        let bt: Vec<f32> = (0..n * k).map(|i| b[(i % k) * n + i / k]).collect();
        let want = naive(&a, &b, m, k, n);
        let mut got = vec![1f32; m * n];
        matmul(
            &mut got,
            Operand::transposed(&at, m, k),
            Operand::transposed(&bt, k, n),
            true,
        );
        for (g, w) in got.iter().zip(&want) {
            assert!((g - (w + 1.0)).abs() < 1e-5);
        }
    }
}
