//! The frames a pair list uses, and the check that each has what scoring needs.

use crate::evaluation::ScoredPair;
use crate::{Error, Result};
use semgraph::pairs::LabelledPair;
use std::collections::BTreeMap;

/// Anything that names two frames: a listed, labelled or scored pair.
pub trait FramePair {
    /// The two frames.
    fn frames(&self) -> (usize, usize);
}

impl FramePair for (usize, usize) {
    fn frames(&self) -> (usize, usize) {
        *self
    }
}

impl FramePair for LabelledPair {
    fn frames(&self) -> (usize, usize) {
        (self.i, self.j)
    }
}

impl FramePair for ScoredPair {
    fn frames(&self) -> (usize, usize) {
        (self.i, self.j)
    }
}

/// The frames of `pairs`, ascending, each once.
pub fn pair_frames<P: FramePair>(pairs: &[P]) -> Vec<usize> {
    let mut frames: Vec<usize> = pairs
        .iter()
        .flat_map(|p| {
            let (i, j) = p.frames();
            [i, j]
        })
        .collect();
    frames.sort_unstable();
    frames.dedup();
    frames
}

/// Checks every frame of `pairs`: `missing(frame)` says what is missing for a frame (e.g.
/// `"graphs/000012.json does not exist"`), `None` when it is there. It is asked once per
/// frame, however many pairs use it.
///
/// # Errors
/// [`Error::MissingFrame`] for the first pair (in list order) with a missing frame, naming
/// `source` (the pair list), the pair and the frame.
pub fn check_pair_frames<P: FramePair>(
    source: &str,
    pairs: &[P],
    missing: impl Fn(usize) -> Option<String>,
) -> Result<()> {
    let absent: BTreeMap<usize, String> = pair_frames(pairs)
        .into_iter()
        .filter_map(|frame| Some((frame, missing(frame)?)))
        .collect();
    if absent.is_empty() {
        return Ok(());
    }
    for p in pairs {
        let (i, j) = p.frames();
        for frame in [i, j] {
            if let Some(what) = absent.get(&frame) {
                return Err(missing_frame(source, p, frame, what.clone()));
            }
        }
    }
    Ok(())
}

/// The error for `frame` of pair `p` of the pairs from `source`, `what` saying what is missing.
pub fn missing_frame(source: &str, p: &impl FramePair, frame: usize, what: String) -> Error {
    let (i, j) = p.frames();
    Error::MissingFrame {
        pairs: source.to_string(),
        i,
        j,
        frame,
        missing: what,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pair(i: usize, j: usize) -> LabelledPair {
        LabelledPair {
            i,
            j,
            positive: false,
            distance: 30.0,
        }
    }

    #[test]
    fn frames_are_sorted_once_and_the_first_missing_is_named() {
        let pairs = [pair(7, 3), pair(3, 9), pair(12, 7)];
        assert_eq!(pair_frames(&pairs), [3, 7, 9, 12]);
        let asked = std::cell::Cell::new(0);
        let has = |f: usize| {
            asked.set(asked.get() + 1);
            (f > 8).then(|| format!("no scan {f:06}.bin"))
        };
        let err = check_pair_frames("08.txt", &pairs, has).unwrap_err();
        assert_eq!(asked.get(), 4); // once per frame
        // (3, 9) comes before (12, 7) in the list.
        assert_eq!(
            err.to_string(),
            "08.txt: pair (3, 9) names frame 9, but no scan 000009.bin"
        );
        assert!(check_pair_frames("08.txt", &pairs, |_| None).is_ok());
        assert_eq!(pair_frames(&[(4usize, 2usize), (2, 2)]), [2, 4]);
    }
}
