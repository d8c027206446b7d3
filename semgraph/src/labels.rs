//! SemanticKITTI `.label` files: one little-endian `u32` per point, the semantic class in the
//! low 16 bits and the instance id in the high 16 bits.

use crate::Result;
use crate::io::{le_words, read, write_atomic};
use std::path::Path;

/// The label of one point.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Label(pub u32);

impl Label {
    /// Packs a raw semantic class and an instance id.
    pub fn new(semantic: u16, instance: u16) -> Label {
        Label(u32::from(semantic) | (u32::from(instance) << 16))
    }

    /// The raw semantic class (low 16 bits).
    pub fn semantic(self) -> u16 {
        (self.0 & 0xffff) as u16
    }

    /// The instance id (high 16 bits); 0 means "no instance".
    pub fn instance(self) -> u16 {
        (self.0 >> 16) as u16
    }
}

/// Parses the bytes of a `.label` file; `path` only names the source in errors.
///
/// # Errors
/// [`crate::Error::BinarySize`] when the size is not a multiple of 4 bytes.
pub fn labels_from_bytes(path: &Path, bytes: &[u8]) -> Result<Vec<Label>> {
    Ok(le_words(path, bytes, 4)?
        .map(|w| Label(u32::from_le_bytes(w)))
        .collect())
}

/// Reads a `.label` file.
///
/// # Errors
/// [`crate::Error::Io`] or [`crate::Error::BinarySize`], naming the file.
pub fn read_labels(path: &Path) -> Result<Vec<Label>> {
    labels_from_bytes(path, &read(path)?)
}

/// Writes a `.label` file (atomically).
///
/// # Errors
/// [`crate::Error::Io`] naming the file.
pub fn write_labels(path: &Path, labels: &[Label]) -> Result<()> {
    let bytes: Vec<u8> = labels.iter().flat_map(|l| l.0.to_le_bytes()).collect();
    write_atomic(path, &bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn packs_semantic_low_and_instance_high() {
        let l = Label::new(10, 7);
        assert_eq!(l.0, 10 | (7 << 16));
        assert_eq!((l.semantic(), l.instance()), (10, 7));
    }

    #[test]
    fn odd_sized_label_file_is_an_error() {
        assert!(labels_from_bytes(Path::new("x.label"), &[1, 2, 3]).is_err());
    }
}
