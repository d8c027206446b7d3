//! Eight `f32` lanes for the host kernels: AVX2 + FMA registers where the CPU has them, plain
//! arrays elsewhere, behind one trait so that a kernel is written once.

/// Values per register.
pub(crate) const LANES: usize = 8;

/// Eight `f32` values in memory.
pub(crate) type Lane = [f32; LANES];

/// The operations of a kernel on [`LANES`] values at once.
pub(crate) trait Lanes: Copy {
    /// A register of [`LANES`] values.
    type V: Copy;
    /// All lanes `x`.
    fn splat(self, x: f32) -> Self::V;
    /// Loads eight values.
    fn load(self, x: &Lane) -> Self::V;
    /// Stores eight values.
    fn store(self, v: Self::V) -> Lane;
    /// `a + b`.
    fn add(self, a: Self::V, b: Self::V) -> Self::V;
    /// `a * b + c`, fused where the CPU has FMA.
    fn mul_add(self, a: Self::V, b: Self::V, c: Self::V) -> Self::V;
    /// `|a - b|`.
    fn abs_diff(self, a: Self::V, b: Self::V) -> Self::V;
    /// `max(a, 0)`.
    fn relu(self, a: Self::V) -> Self::V;
}

/// Lanes as arrays (any CPU; the compiler vectorises what it can).
#[derive(Clone, Copy)]
pub(crate) struct Portable;

impl Lanes for Portable {
    type V = Lane;

    #[inline(always)]
    fn splat(self, x: f32) -> Lane {
        [x; LANES]
    }

    #[inline(always)]
    fn load(self, x: &Lane) -> Lane {
        *x
    }

    #[inline(always)]
    fn store(self, v: Lane) -> Lane {
        v
    }

    #[inline(always)]
    fn add(self, a: Lane, b: Lane) -> Lane {
        std::array::from_fn(|l| a[l] + b[l])
    }

    #[inline(always)]
    fn mul_add(self, a: Lane, b: Lane, c: Lane) -> Lane {
        std::array::from_fn(|l| a[l] * b[l] + c[l])
    }

    #[inline(always)]
    fn abs_diff(self, a: Lane, b: Lane) -> Lane {
        std::array::from_fn(|l| (a[l] - b[l]).abs())
    }

    #[inline(always)]
    fn relu(self, a: Lane) -> Lane {
        a.map(|x| x.max(0.0))
    }
}

#[cfg(target_arch = "x86_64")]
pub(crate) use avx2::Avx2Fma;

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::{LANES, Lane, Lanes};
    use std::arch::x86_64::{
        __m256, _mm256_add_ps, _mm256_andnot_ps, _mm256_fmadd_ps, _mm256_loadu_ps, _mm256_max_ps,
        _mm256_set1_ps, _mm256_setzero_ps, _mm256_storeu_ps, _mm256_sub_ps,
    };

    /// AVX2 registers with FMA; a value exists only where the CPU has both.
    #[derive(Clone, Copy)]
    pub(crate) struct Avx2Fma(());

    impl Avx2Fma {
        /// The lanes, when this CPU has AVX2 and FMA.
        pub(crate) fn detect() -> Option<Self> {
            (std::arch::is_x86_feature_detected!("avx2")
                && std::arch::is_x86_feature_detected!("fma"))
            .then_some(Avx2Fma(()))
        }
    }

    // SAFETY (every `unsafe` below): an `Avx2Fma` exists only after `detect` found AVX2 and
    // FMA, and the pointers come from references to eight `f32`.
    impl Lanes for Avx2Fma {
        type V = __m256;

        #[inline(always)]
        fn splat(self, x: f32) -> __m256 {
            unsafe { _mm256_set1_ps(x) }
        }

        #[inline(always)]
        fn load(self, x: &Lane) -> __m256 {
            unsafe { _mm256_loadu_ps(x.as_ptr()) }
        }

        #[inline(always)]
        fn store(self, v: __m256) -> Lane {
            let mut out = [0.0; LANES];
            unsafe { _mm256_storeu_ps(out.as_mut_ptr(), v) };
            out
        }

        #[inline(always)]
        fn add(self, a: __m256, b: __m256) -> __m256 {
            unsafe { _mm256_add_ps(a, b) }
        }

        #[inline(always)]
        fn mul_add(self, a: __m256, b: __m256, c: __m256) -> __m256 {
            unsafe { _mm256_fmadd_ps(a, b, c) }
        }

        #[inline(always)]
        fn abs_diff(self, a: __m256, b: __m256) -> __m256 {
            unsafe { _mm256_andnot_ps(_mm256_set1_ps(-0.0), _mm256_sub_ps(a, b)) }
        }

        #[inline(always)]
        fn relu(self, a: __m256) -> __m256 {
            unsafe { _mm256_max_ps(a, _mm256_setzero_ps()) }
        }
    }
}
