//! File helpers shared by the readers and writers.

use crate::{Error, Result};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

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
    let tmp = temporary_path(path);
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

/// A temporary path beside `path`: `NAME.PID-CALL.tmp`, unique to the process and the call,
/// so that threads writing one path never share it.
fn temporary_path(path: &Path) -> PathBuf {
    static CALLS: AtomicU64 = AtomicU64::new(0);
    let call = CALLS.fetch_add(1, Ordering::Relaxed);
    let mut name = path.file_name().unwrap_or_default().to_os_string();
    name.push(format!(".{}-{call}.tmp", std::process::id()));
    path.with_file_name(name)
}

/// Writes a command's output files together, into `dir` (created if missing): `write`
/// writes them into an empty temporary folder inside `dir` (any writer, at the paths it is
/// given), and only when it succeeds are they moved into `dir`, replacing the files of the
/// same names. When `write` fails, or a file cannot be moved, `dir` is left as it was (a
/// folder this call created is removed again): a command's outputs appear together or not
/// at all, and an old run's files never sit beside a new run's.
///
/// # Errors
/// `write`'s error; [`Error::Io`] naming the folder or a file that cannot be moved;
/// [`Error::Invalid`] when `write` made a subfolder (only files are moved) or a folder
/// stands where an output file goes.
///
/// ```
/// let dir = tempfile::tempdir().unwrap();
/// let out = dir.path().join("run");
/// let failed: semgraph::Result<()> = semgraph::write_folder_atomic(&out, |staging| {
///     semgraph::write_atomic(&staging.join("a.txt"), b"first")?;
///     Err(semgraph::Error::Invalid { context: "b.txt".into(), reason: "failed".into() })
/// });
/// assert!(failed.is_err() && !out.exists());
/// semgraph::write_folder_atomic(&out, |staging| semgraph::write_atomic(&staging.join("a.txt"), b"1"))
///     .unwrap();
/// assert_eq!(std::fs::read(out.join("a.txt")).unwrap(), b"1");
/// ```
pub fn write_folder_atomic<T, E: From<Error>>(
    dir: &Path,
    write: impl FnOnce(&Path) -> Result<T, E>,
) -> Result<T, E> {
    let created = !dir.exists();
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let mut staging = Staging {
        path: temporary_path(&dir.join("output")),
        created: created.then(|| dir.to_path_buf()),
    };
    std::fs::create_dir(&staging.path).map_err(|e| Error::io(&staging.path, e))?;
    let value = write(&staging.path)?;
    staging.publish(dir)?;
    Ok(value)
}

/// The temporary folder of [`write_folder_atomic`]; removed when dropped, with the output
/// folder when this call created it and nothing was published.
struct Staging {
    path: PathBuf,
    created: Option<PathBuf>,
}

impl Staging {
    /// Moves every staged file into `dir`; on any failure, puts back what was moved.
    fn publish(&mut self, dir: &Path) -> Result<()> {
        let mut names = Vec::new();
        for entry in std::fs::read_dir(&self.path).map_err(|e| Error::io(&self.path, e))? {
            let entry = entry.map_err(|e| Error::io(&self.path, e))?;
            let kind = entry.file_type().map_err(|e| Error::io(entry.path(), e))?;
            let target = dir.join(entry.file_name());
            if !kind.is_file() {
                return Err(Error::invalid(
                    target.display().to_string(),
                    "an output that is not a file (only files are moved into the folder)",
                ));
            }
            if target.is_dir() {
                return Err(Error::invalid(
                    target.display().to_string(),
                    "a folder stands where this output file goes",
                ));
            }
            names.push(entry.file_name());
        }
        names.sort();
        // (target, where the file it replaced was put aside)
        let mut moved: Vec<(PathBuf, Option<PathBuf>)> = Vec::new();
        for name in names {
            let target = dir.join(&name);
            if let Err(e) = move_aside_and_in(&self.path.join(&name), &target, &mut moved) {
                for (target, previous) in moved.into_iter().rev() {
                    let _ = std::fs::remove_file(&target);
                    if let Some(previous) = previous {
                        let _ = std::fs::rename(previous, &target);
                    }
                }
                return Err(e);
            }
        }
        for previous in moved.into_iter().filter_map(|(_, previous)| previous) {
            let _ = std::fs::remove_file(previous);
        }
        self.created = None;
        Ok(())
    }
}

/// Moves `from` to `target`, first putting an existing `target` aside; records the move.
fn move_aside_and_in(
    from: &Path,
    target: &Path,
    moved: &mut Vec<(PathBuf, Option<PathBuf>)>,
) -> Result<()> {
    let previous = match std::fs::symlink_metadata(target) {
        Ok(_) => {
            let aside = temporary_path(target);
            std::fs::rename(target, &aside).map_err(|e| Error::io(target, e))?;
            Some(aside)
        }
        Err(_) => None,
    };
    if let Err(e) = std::fs::rename(from, target) {
        if let Some(previous) = previous {
            let _ = std::fs::rename(previous, target);
        }
        return Err(Error::io(target, e));
    }
    moved.push((target.to_path_buf(), previous));
    Ok(())
}

impl Drop for Staging {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.path);
        if let Some(dir) = &self.created {
            let _ = std::fs::remove_dir(dir); // only when empty
        }
    }
}

/// Opens `path` for reading once it is known to be a regular file (or a link to one): the
/// one way every reader of the crate opens its input. A FIFO would block the open until a
/// writer came, and a device would never end.
///
/// # Errors
/// [`Error::Io`] naming the file; [`Error::NotAFile`] naming it and what it is instead.
pub(crate) fn open_regular(path: &Path) -> Result<std::fs::File> {
    let kind = std::fs::metadata(path)
        .map_err(|e| Error::io(path, e))?
        .file_type();
    if !kind.is_file() {
        return Err(Error::NotAFile {
            path: path.into(),
            kind: kind_name(kind),
        });
    }
    std::fs::File::open(path).map_err(|e| Error::io(path, e))
}

/// What a file that is not a regular file is, in words.
fn kind_name(kind: std::fs::FileType) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    if kind.is_dir() {
        "a folder"
    } else if kind.is_fifo() {
        "a FIFO"
    } else if kind.is_socket() {
        "a socket"
    } else if kind.is_char_device() || kind.is_block_device() {
        "a device"
    } else {
        "a special file"
    }
}

/// Reads a whole file, naming it in the error.
pub(crate) fn read(path: &Path) -> Result<Vec<u8>> {
    let mut bytes = Vec::new();
    open_regular(path)?
        .read_to_end(&mut bytes)
        .map_err(|e| Error::io(path, e))?;
    Ok(bytes)
}

/// Reads a whole text file, naming it in the error.
pub(crate) fn read_text(path: &Path) -> Result<String> {
    let mut text = String::new();
    open_regular(path)?
        .read_to_string(&mut text)
        .map_err(|e| Error::io(path, e))?;
    Ok(text)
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

/// Name of the lock file a run holds in its output folder.
pub const LOCK_FILE: &str = ".semloop.lock";

/// An exclusive claim on an output folder, held while it lives (see [`lock_output`]).
///
/// The claim is an OS file lock on `DIR/.semloop.lock`: it ends when the value is dropped or
/// the process dies, so a run that was killed never leaves the folder claimed.
#[derive(Debug)]
pub struct OutputLock {
    _file: std::fs::File,
}

/// Claims `dir` (created if missing) for one run, so that two runs writing into the same
/// folder cannot interleave their files. Once claimed, the temporary files and folders that
/// killed runs left behind ([`write_atomic`]'s and [`write_folder_atomic`]'s
/// `NAME.PID-CALL.tmp`, anywhere under `dir`) are removed.
///
/// # Errors
/// [`Error::Io`] naming the lock file when it cannot be created, [`Error::Invalid`] naming
/// the folder when another run holds it.
pub fn lock_output(dir: &Path) -> Result<OutputLock> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let path = dir.join(LOCK_FILE);
    let file = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .map_err(|e| Error::io(&path, e))?;
    match file.try_lock() {
        Ok(()) => {
            remove_stale_temporaries(dir)?;
            Ok(OutputLock { _file: file })
        }
        Err(std::fs::TryLockError::WouldBlock) => Err(Error::invalid(
            dir.display().to_string(),
            "another run is writing into this folder; wait for it or use another --out",
        )),
        Err(std::fs::TryLockError::Error(e)) => Err(Error::io(&path, e)),
    }
}

/// Whether `name` is a temporary file of [`write_atomic`]: `NAME.PID-CALL.tmp` (or
/// `NAME.PID.tmp`, as earlier versions named them).
fn is_temporary(name: &std::ffi::OsStr) -> bool {
    let number = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    name.to_str()
        .and_then(|n| n.strip_suffix(".tmp"))
        .and_then(|n| n.rsplit_once('.'))
        .is_some_and(|(_, id)| match id.split_once('-') {
            Some((pid, call)) => number(pid) && number(call),
            None => number(id),
        })
}

/// Removes [`write_atomic`]'s temporary files under `dir`, recursively.
fn remove_stale_temporaries(dir: &Path) -> Result<()> {
    for entry in std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))? {
        let entry = entry.map_err(|e| Error::io(dir, e))?;
        let path = entry.path();
        let kind = entry.file_type().map_err(|e| Error::io(&path, e))?;
        if kind.is_dir() && is_temporary(&entry.file_name()) {
            // A killed run's staging folder (see `write_folder_atomic`).
            std::fs::remove_dir_all(&path).map_err(|e| Error::io(&path, e))?;
        } else if kind.is_dir() {
            remove_stale_temporaries(&path)?;
        } else if kind.is_file() && is_temporary(&entry.file_name()) {
            std::fs::remove_file(&path).map_err(|e| Error::io(&path, e))?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_write_atomic_temporaries_count_as_stale() {
        for (name, stale) in [
            ("000001.json.4242.tmp", true),
            ("poses.txt.7.tmp", true),
            ("notes.tmp", false),
            ("000001.json..tmp", false),
            ("000001.json.42a.tmp", false),
            ("000001.json.4242-17.tmp", true),
            ("000001.json.4242-.tmp", false),
            ("000001.json.-17.tmp", false),
            ("000001.json", false),
        ] {
            assert_eq!(is_temporary(name.as_ref()), stale, "{name}");
        }
    }

    #[test]
    fn a_folder_write_that_fails_leaves_the_old_outputs_alone() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("run");
        let write = |text: &'static str, fail: bool| {
            write_folder_atomic(&out, |staging| {
                write_atomic(&staging.join("odometry.txt"), text.as_bytes())?;
                if fail {
                    return Err(Error::invalid("metrics", "failed"));
                }
                write_atomic(&staging.join("metrics.json"), text.as_bytes())
            })
        };
        write("old", false).unwrap();
        write("new", true).unwrap_err();
        for name in ["odometry.txt", "metrics.json"] {
            assert_eq!(std::fs::read_to_string(out.join(name)).unwrap(), "old");
        }
        // A folder where an output file goes: refused before anything is moved.
        std::fs::remove_file(out.join("metrics.json")).unwrap();
        std::fs::create_dir(out.join("metrics.json")).unwrap();
        let err = write("new", false).unwrap_err().to_string();
        assert!(
            err.contains("metrics.json") && err.contains("a folder"),
            "{err}"
        );
        assert_eq!(
            std::fs::read_to_string(out.join("odometry.txt")).unwrap(),
            "old"
        );
        std::fs::remove_dir(out.join("metrics.json")).unwrap();
        write("new", false).unwrap();
        let mut names: Vec<_> = std::fs::read_dir(&out)
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        names.sort();
        assert_eq!(names, ["metrics.json", "odometry.txt"]);
        assert_eq!(
            std::fs::read_to_string(out.join("metrics.json")).unwrap(),
            "new"
        );
    }

    #[test]
    fn a_killed_runs_staging_folder_is_removed_by_the_next_claim() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out");
        std::fs::create_dir_all(out.join("output.4242-3.tmp")).unwrap();
        std::fs::write(out.join("output.4242-3.tmp/metrics.json"), "{}").unwrap();
        let _claim = lock_output(&out).unwrap();
        assert!(!out.join("output.4242-3.tmp").exists());
    }

    #[test]
    fn a_fifo_is_refused_without_being_opened() {
        let dir = tempfile::tempdir().unwrap();
        let fifo = dir.path().join("000000.bin");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status();
        if !made.is_ok_and(|s| s.success()) {
            eprintln!("skipping: mkfifo is not available");
            return;
        }
        // Opening it would wait for a writer for ever; the check comes first.
        let err = read(&fifo).unwrap_err().to_string();
        assert!(
            err.contains("000000.bin") && err.contains("a FIFO, not a regular file"),
            "{err}"
        );
        let err = read_text(dir.path()).unwrap_err().to_string();
        assert!(err.contains("a folder, not a regular file"), "{err}");
    }

    #[test]
    fn a_second_claim_is_refused_until_the_first_ends() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out");
        std::fs::create_dir_all(out.join("00")).unwrap();
        std::fs::write(out.join("00/000000.json.99.tmp"), "half").unwrap();
        std::fs::write(out.join("00/000001.json"), "{}").unwrap();
        let first = lock_output(&out).unwrap();
        assert!(!out.join("00/000000.json.99.tmp").exists());
        assert!(out.join("00/000001.json").exists());
        let second = lock_output(&out).unwrap_err().to_string();
        assert!(
            second.contains("another run is writing into this folder"),
            "{second}"
        );
        assert!(second.contains(&out.display().to_string()), "{second}");
        drop(first);
        assert!(lock_output(&out).is_ok());
    }
}
