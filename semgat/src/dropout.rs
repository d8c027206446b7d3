//! Dropout masks from a counter-based generator that the caller seeds.
//!
//! Whether element `i` of the mask at site `s` survives is a hash of `(seed, s, i)`
//! (SplitMix64 at counter `i` of the stream of `(seed, s)`): no generator state, so the fused
//! kernels (any thread, any order) and the burn-op reference draw the same masks, and a
//! resumed run that passes the same per-step seed reproduces the same weights.

use burn::prelude::*;

/// Where a dropout mask applies (each site draws its own stream).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Site {
    /// The output of graph layer `layer` of branch `branch` (after its LeakyReLU).
    Layer {
        /// The branch, in encoder order (geometry, centroid, semantic).
        branch: usize,
        /// The layer within the branch.
        layer: usize,
    },
    /// The attention weights of the fusion's self-attention.
    FusionAttention,
    /// The attention weights of the pooling's self-attention.
    PoolingAttention,
}

impl Site {
    fn id(self) -> u64 {
        match self {
            Site::Layer { branch, layer } => ((branch as u64) << 16) | layer as u64,
            Site::FusionAttention => 1 << 40,
            Site::PoolingAttention => 2 << 40,
        }
    }
}

/// The dropout of one forward pass: its rate and the seed of its masks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Dropout {
    /// Probability that an element is zeroed.
    pub rate: f64,
    /// Seed of this pass's masks.
    pub seed: u64,
}

impl Dropout {
    /// The dropout of a pass, `None` when nothing would be dropped.
    pub(crate) fn new(rate: f64, seed: Option<u64>) -> Option<Self> {
        seed.filter(|_| rate > 0.0)
            .map(|seed| Dropout { rate, seed })
    }

    /// The mask of `site`.
    pub(crate) fn mask(&self, site: Site) -> Mask {
        let rate = self.rate.clamp(0.0, 1.0);
        Mask {
            stream: mix(self.seed ^ mix(site.id().wrapping_add(GOLDEN))),
            threshold: (rate * 4_294_967_296.0).round() as u64,
            scale: if rate < 1.0 {
                (1.0 / (1.0 - rate)) as f32
            } else {
                0.0
            },
        }
    }
}

const GOLDEN: u64 = 0x9e37_79b9_7f4a_7c15;

/// SplitMix64's finaliser.
#[inline(always)]
fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The mask of one site: element `i` is `0` or `1 / (1 - rate)` (inverted dropout).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Mask {
    stream: u64,
    threshold: u64,
    scale: f32,
}

impl Mask {
    /// The factor of element `index`.
    #[inline(always)]
    pub(crate) fn value(&self, index: usize) -> f32 {
        let u = mix(self
            .stream
            .wrapping_add((index as u64).wrapping_mul(GOLDEN)));
        if u >> 32 >= self.threshold {
            self.scale
        } else {
            0.0
        }
    }

    /// Multiplies `values` (elements `first..first + values.len()`) by the mask.
    #[inline(always)]
    pub(crate) fn apply(&self, first: usize, values: &mut [f32]) {
        for (i, v) in values.iter_mut().enumerate() {
            *v *= self.value(first + i);
        }
    }

    /// The mask as a tensor of `shape` (elements in row-major order).
    pub(crate) fn tensor<B: Backend, const D: usize>(
        &self,
        shape: [usize; D],
        device: &B::Device,
    ) -> Tensor<B, D> {
        let len = shape.iter().product();
        let values: Vec<f32> = (0..len).map(|i| self.value(i)).collect();
        Tensor::from_data(TensorData::new(values, shape), device)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn masks_drop_the_requested_share_and_rescale_the_rest() {
        let mask = Dropout {
            rate: 0.05,
            seed: 3,
        }
        .mask(Site::FusionAttention);
        let n = 200_000;
        let dropped = (0..n).filter(|&i| mask.value(i) == 0.0).count();
        let share = dropped as f64 / n as f64;
        // Binomial standard deviation at n = 2e5 is 0.0005.
        assert!((share - 0.05).abs() < 0.0025, "dropped {share}");
        assert!((0..n).all(|i| [0.0, 1.0 / 0.95].contains(&(mask.value(i) as f64 as f32))));
    }

    #[test]
    fn sites_and_seeds_draw_different_masks() {
        let draw = |seed: u64, site: Site| -> Vec<f32> {
            let mask = Dropout { rate: 0.5, seed }.mask(site);
            (0..256).map(|i| mask.value(i)).collect()
        };
        let a = draw(
            1,
            Site::Layer {
                branch: 0,
                layer: 0,
            },
        );
        assert_eq!(
            a,
            draw(
                1,
                Site::Layer {
                    branch: 0,
                    layer: 0
                }
            )
        );
        assert_ne!(
            a,
            draw(
                2,
                Site::Layer {
                    branch: 0,
                    layer: 0
                }
            )
        );
        assert_ne!(
            a,
            draw(
                1,
                Site::Layer {
                    branch: 0,
                    layer: 1
                }
            )
        );
        assert_ne!(
            a,
            draw(
                1,
                Site::Layer {
                    branch: 1,
                    layer: 0
                }
            )
        );
        assert_ne!(a, draw(1, Site::PoolingAttention));
    }

    #[test]
    fn no_seed_or_no_rate_means_no_dropout() {
        assert_eq!(Dropout::new(0.05, None), None);
        assert_eq!(Dropout::new(0.0, Some(4)), None);
        assert!(Dropout::new(0.05, Some(4)).is_some());
    }
}
