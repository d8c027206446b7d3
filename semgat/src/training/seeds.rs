//! Seeds of the random steps of training, each derived from the run's seed and the step's
//! place in the run, so that no generator state has to be saved for a resume: epoch `e`
//! shuffles, subsamples and augments with generators seeded from `(seed, e, ...)` only.

/// The random steps of a run; each draws from its own stream.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Stream {
    /// Initial weights.
    Init = 1,
    /// The order of the training pairs in an epoch.
    Shuffle = 2,
    /// Node subsampling and augmentation of one drawn pair.
    Draw = 3,
    /// Dropout masks of one optimiser step.
    Dropout = 4,
    /// Node subsampling of a validation graph (the same in every epoch).
    Validation = 5,
}

/// SplitMix64's finaliser: a bijective mix of 64 bits.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The seed of `stream` at position `(a, b)` of a run seeded with `seed`.
pub(crate) fn derive(seed: u64, stream: Stream, a: u64, b: u64) -> u64 {
    mix(mix(mix(seed ^ mix(stream as u64)) ^ a) ^ b)
}

/// The seed of the dropout masks of optimiser step `step` of epoch `epoch` (both from 0) in
/// a run seeded with `seed`; the training loop hands it to the model's forward pass.
pub fn step_seed(seed: u64, epoch: usize, step: usize) -> u64 {
    derive(seed, Stream::Dropout, epoch as u64, step as u64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_and_positions_give_distinct_seeds() {
        let mut seen = std::collections::HashSet::new();
        for stream in [Stream::Init, Stream::Shuffle, Stream::Draw, Stream::Dropout] {
            for a in 0..20 {
                for b in 0..20 {
                    assert!(seen.insert(derive(7, stream, a, b)), "{stream:?} {a} {b}");
                }
            }
        }
        assert_ne!(step_seed(0, 1, 2), step_seed(1, 1, 2));
        assert_eq!(step_seed(3, 1, 2), derive(3, Stream::Dropout, 1, 2));
    }
}
