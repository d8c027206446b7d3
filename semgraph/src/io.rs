//! File helpers shared by the readers and writers.

use crate::{Error, Result};
use std::io::Write;
use std::path::Path;

/// Writes `bytes` to `path` atomically: to a temporary file beside it, then renamed.
///
/// A reader never sees a half-written file, and an interrupted run leaves at most a
/// `.tmp` file behind. Parent directories are created.
///
/// # Errors
/// [`Error::Io`] naming `path` when the directory, the temporary file or the rename fails.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    }
    let mut tmp_name = path.file_name().unwrap_or_default().to_os_string();
    tmp_name.push(format!(".{}.tmp", std::process::id()));
    let tmp = path.with_file_name(tmp_name);
    let result = (|| {
        let mut file = std::fs::File::create(&tmp)?;
        file.write_all(bytes)?;
        file.sync_data()?;
        std::fs::rename(&tmp, path)
    })();
    result.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        Error::io(path, e)
    })
}

/// Reads a whole file, naming it in the error.
pub(crate) fn read(path: &Path) -> Result<Vec<u8>> {
    std::fs::read(path).map_err(|e| Error::io(path, e))
}

/// Reads a whole text file, naming it in the error.
pub(crate) fn read_text(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|e| Error::io(path, e))
}

/// Splits `bytes` into little-endian 4-byte words, checking that whole records of
/// `record` bytes fit.
pub(crate) fn le_words<'a>(
    path: &Path,
    bytes: &'a [u8],
    record: usize,
) -> Result<impl Iterator<Item = [u8; 4]> + 'a> {
    if !bytes.len().is_multiple_of(record) {
        return Err(Error::BinarySize {
            path: path.into(),
            len: bytes.len() as u64,
            record,
        });
    }
    Ok(bytes.chunks_exact(4).map(|w| [w[0], w[1], w[2], w[3]]))
}
