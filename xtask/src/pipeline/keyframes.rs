//! What a loop scorer keeps per keyframe (a graph vector, a scan descriptor), in keyframe
//! order, and the scorer's errors.

use semreg::Error;

/// A loop scorer's error, from any message.
pub(crate) fn scorer_error(e: impl std::fmt::Display) -> Error {
    Error::Scorer(e.to_string())
}

/// One item per keyframe, added in the order 0, 1, 2, ...
#[derive(Debug)]
pub(crate) struct Keyframes<T> {
    items: Vec<T>,
}

impl<T> Keyframes<T> {
    /// No keyframe yet.
    pub(crate) fn new() -> Self {
        Keyframes { items: Vec::new() }
    }

    /// Adds keyframe `keyframe`, made by `make` once it is known to be the next one.
    pub(crate) fn add(
        &mut self,
        keyframe: usize,
        make: impl FnOnce() -> semreg::Result<T>,
    ) -> semreg::Result<()> {
        if keyframe != self.items.len() {
            return Err(scorer_error(format!(
                "keyframe {keyframe} after {}",
                self.items.len()
            )));
        }
        self.items.push(make()?);
        Ok(())
    }

    /// The item of keyframe `keyframe`.
    pub(crate) fn get(&self, keyframe: usize) -> semreg::Result<&T> {
        self.items
            .get(keyframe)
            .ok_or_else(|| scorer_error(format!("keyframe {keyframe} was never added")))
    }
}
