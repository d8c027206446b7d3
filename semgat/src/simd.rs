//! The one SIMD strategy of the host kernels: safe bodies compiled for several CPU tiers,
//! the widest the CPU has chosen at run time ([`dispatch_wide!`]).
//!
//! Rust neither reorders float sums nor contracts `a * b + c` into a fused multiply-add, so
//! a body gives the same bits on every tier; a kernel that wants fused multiply-adds calls
//! [`f32::mul_add`], which is one instruction on the AVX2 and AVX-512 tiers (they enable
//! FMA) and the correctly rounded library routine on the baseline, again the same bits.
//!
//! `SEMGAT_SIMD=baseline|avx2|avx512` caps the tier (read once, at the first kernel call);
//! a tier the CPU lacks is never used, whatever the variable says.

use std::sync::OnceLock;
use std::sync::atomic::{AtomicU8, Ordering};

/// A set of CPU features the kernels are compiled for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum SimdTier {
    /// The target's baseline (SSE2 on x86-64; the only tier elsewhere).
    Baseline,
    /// AVX2 with FMA.
    Avx2,
    /// AVX-512F.
    Avx512,
}

impl SimdTier {
    /// Every tier, narrowest first.
    pub const ALL: [SimdTier; 3] = [SimdTier::Baseline, SimdTier::Avx2, SimdTier::Avx512];

    /// The name `SEMGAT_SIMD` takes.
    pub fn name(self) -> &'static str {
        match self {
            SimdTier::Baseline => "baseline",
            SimdTier::Avx2 => "avx2",
            SimdTier::Avx512 => "avx512",
        }
    }

    /// Whether this CPU can run the tier.
    pub fn is_available(self) -> bool {
        #[cfg(target_arch = "x86_64")]
        {
            match self {
                SimdTier::Baseline => true,
                SimdTier::Avx2 => {
                    std::arch::is_x86_feature_detected!("avx2")
                        && std::arch::is_x86_feature_detected!("fma")
                }
                SimdTier::Avx512 => std::arch::is_x86_feature_detected!("avx512f"),
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            self == SimdTier::Baseline
        }
    }

    fn code(self) -> u8 {
        self as u8 + 1
    }

    fn from_code(code: u8) -> Option<SimdTier> {
        SimdTier::ALL
            .get(usize::from(code).checked_sub(1)?)
            .copied()
    }
}

/// The cap set by [`set_simd_cap`] (0: none, then `SEMGAT_SIMD`'s).
static CAP: AtomicU8 = AtomicU8::new(0);

/// The cap `SEMGAT_SIMD` names (none when unset or unknown, with a message for the latter).
fn environment_cap() -> Option<SimdTier> {
    static FROM_ENV: OnceLock<Option<SimdTier>> = OnceLock::new();
    *FROM_ENV.get_or_init(|| {
        let value = std::env::var("SEMGAT_SIMD").ok()?;
        let tier = SimdTier::ALL.into_iter().find(|t| t.name() == value);
        if tier.is_none() {
            eprintln!("SEMGAT_SIMD={value} is not baseline, avx2 or avx512; ignored");
        }
        tier
    })
}

/// Caps the tier of every kernel called after it (`None`: back to `SEMGAT_SIMD`'s cap, or
/// the widest the CPU has). The results are the same bits on every tier; the cap is for
/// measuring and testing the tiers.
pub fn set_simd_cap(cap: Option<SimdTier>) {
    CAP.store(cap.map_or(0, SimdTier::code), Ordering::Relaxed);
}

/// The tier the kernels run on now: the widest the CPU has, within the cap.
pub fn simd_tier() -> SimdTier {
    let cap = SimdTier::from_code(CAP.load(Ordering::Relaxed))
        .or_else(environment_cap)
        .unwrap_or(SimdTier::Avx512);
    SimdTier::ALL
        .into_iter()
        .rev()
        .find(|t| *t <= cap && t.is_available())
        .unwrap_or(SimdTier::Baseline)
}

/// Defines the kernel `$name`, whose safe body is compiled for each [`SimdTier`] and run on
/// [`simd_tier`]'s.
///
/// Written `fn name<const H: usize>(..) by_heads(expr) { .. }` (no return value), the body is
/// generic over a constant head count `H` and runs as `H = 8` or `16` when `expr` is that
/// count (so that the per-head loops compile to whole vectors: with a count known only at
/// run time the compiler vectorises for long runs and leaves 8 or 16 heads to a 4-lane
/// remainder loop) and as `H = 0` (the count read at run time) otherwise. The same arithmetic
/// either way.
macro_rules! dispatch_wide {
    ($(#[$meta:meta])* $vis:vis fn $name:ident<const $h:ident: usize>(
        $($arg:ident: $ty:ty),* $(,)?
    ) by_heads($heads:expr) $body:block) => {
        $(#[$meta])*
        #[allow(clippy::too_many_arguments)]
        $vis fn $name($($arg: $ty),*) {
            #[inline(always)]
            #[allow(clippy::too_many_arguments)]
            fn by_count<const $h: usize>($($arg: $ty),*) $body
            #[inline(always)]
            #[allow(clippy::too_many_arguments)]
            fn body($($arg: $ty),*) {
                match $heads {
                    8 => by_count::<8>($($arg),*),
                    16 => by_count::<16>($($arg),*),
                    _ => by_count::<0>($($arg),*),
                }
            }
            $crate::simd::dispatch_wide!(@tiers ($($arg: $ty),*))
        }
    };
    ($(#[$meta:meta])* $vis:vis fn $name:ident($($arg:ident: $ty:ty),* $(,)?) $(-> $ret:ty)?
        $body:block) => {
        $(#[$meta])*
        #[allow(clippy::too_many_arguments)]
        $vis fn $name($($arg: $ty),*) $(-> $ret)? {
            #[inline(always)]
            #[allow(clippy::too_many_arguments)]
            fn body($($arg: $ty),*) $(-> $ret)? $body
            $crate::simd::dispatch_wide!(@tiers ($($arg: $ty),*) $(-> $ret)?)
        }
    };
    // `body` on the current tier.
    (@tiers ($($arg:ident: $ty:ty),*) $(-> $ret:ty)?) => {{
        #[cfg(target_arch = "x86_64")]
        match $crate::simd::simd_tier() {
            $crate::simd::SimdTier::Avx512 => {
                #[target_feature(enable = "avx512f,avx2,fma")]
                #[allow(clippy::too_many_arguments)]
                fn wide($($arg: $ty),*) $(-> $ret)? {
                    body($($arg),*)
                }
                // SAFETY: `simd_tier` returns a tier only when the CPU has its features.
                return unsafe { wide($($arg),*) };
            }
            $crate::simd::SimdTier::Avx2 => {
                #[target_feature(enable = "avx2,fma")]
                #[allow(clippy::too_many_arguments)]
                fn wide($($arg: $ty),*) $(-> $ret)? {
                    body($($arg),*)
                }
                // SAFETY: `simd_tier` returns a tier only when the CPU has its features.
                return unsafe { wide($($arg),*) };
            }
            $crate::simd::SimdTier::Baseline => {}
        }
        body($($arg),*)
    }};
}
pub(crate) use dispatch_wide;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cap_limits_the_tier_and_unset_gives_the_widest_available() {
        set_simd_cap(Some(SimdTier::Baseline));
        assert_eq!(simd_tier(), SimdTier::Baseline);
        set_simd_cap(Some(SimdTier::Avx512));
        let widest = SimdTier::ALL
            .into_iter()
            .rev()
            .find(|t| t.is_available())
            .unwrap();
        assert_eq!(simd_tier(), widest);
        set_simd_cap(None);
        assert!(simd_tier().is_available());
    }
}
