//! The SemanticKITTI directory layout: `DATASET/sequences/NN/{velodyne,labels}/NNNNNN.*`,
//! `poses.txt` and `calib.txt`.

use crate::calib::{lidar_poses, read_calib};
use crate::math::Iso3;
use crate::poses::read_poses;
use crate::scan::LabelledScan;
use crate::{Error, Result};
use std::path::{Path, PathBuf};

/// The files of one sequence of a SemanticKITTI-layout dataset.
#[derive(Clone, Debug, PartialEq)]
pub struct SequenceDir {
    /// `DATASET/sequences/NN`.
    pub root: PathBuf,
    /// Name of the label directory: `labels` (ground truth) or e.g. `predictions`.
    pub labels_dir: String,
}

impl SequenceDir {
    /// The sequence `sequence` (e.g. `"08"`) of the dataset at `dataset`, ground-truth labels.
    pub fn new(dataset: &Path, sequence: &str) -> SequenceDir {
        SequenceDir {
            root: dataset.join("sequences").join(sequence),
            labels_dir: "labels".into(),
        }
    }

    /// Uses another label directory (e.g. `predictions` for a segmentation network's output).
    pub fn with_labels_dir(mut self, dir: &str) -> SequenceDir {
        self.labels_dir = dir.into();
        self
    }

    /// The `.bin` file of a frame.
    pub fn velodyne(&self, frame: usize) -> PathBuf {
        self.root.join("velodyne").join(format!("{frame:06}.bin"))
    }

    /// The `.label` file of a frame.
    pub fn labels(&self, frame: usize) -> PathBuf {
        self.root
            .join(&self.labels_dir)
            .join(format!("{frame:06}.label"))
    }

    /// `poses.txt` (camera frame, one line per frame).
    pub fn poses(&self) -> PathBuf {
        self.root.join("poses.txt")
    }

    /// `calib.txt`.
    pub fn calib(&self) -> PathBuf {
        self.root.join("calib.txt")
    }

    /// Frame numbers that have a `.bin` file named as [`SequenceDir::velodyne`] names it
    /// (`000123.bin`), ascending; other files are not frames.
    ///
    /// # Errors
    /// [`Error::Io`] when the velodyne directory cannot be listed.
    pub fn frames(&self) -> Result<Vec<usize>> {
        frame_files(&self.root.join("velodyne"), "bin")
    }

    /// The camera-frame poses of `poses.txt`.
    ///
    /// # Errors
    /// [`Error::Io`] or [`Error::Parse`] naming the file.
    pub fn camera_poses(&self) -> Result<Vec<Iso3>> {
        read_poses(&self.poses())
    }

    /// The LiDAR-frame poses (`Tr^-1 * P * Tr`).
    ///
    /// # Errors
    /// As [`SequenceDir::camera_poses`], and for `calib.txt`.
    pub fn lidar_poses(&self) -> Result<Vec<Iso3>> {
        Ok(lidar_poses(
            &self.camera_poses()?,
            &read_calib(&self.calib())?,
        ))
    }

    /// Reads a frame's scan and labels.
    ///
    /// # Errors
    /// As [`LabelledScan::read`].
    pub fn read_frame(&self, frame: usize) -> Result<LabelledScan> {
        LabelledScan::read(&self.velodyne(frame), &self.labels(frame))
    }
}

/// Checks that `name` can name a sequence: one path component of ASCII letters, digits,
/// `_` and `-` (`00`, `08`, KITTI-360's `2013_05_28_drive_0000_sync`), at most 64
/// characters. A sequence name becomes a folder under an output (`OUT/sequences/NN`,
/// `OUT/NN`): `..`, `/abs/path` or an empty name would write outside it, or into it.
///
/// # Errors
/// [`Error::Invalid`] naming the sequence and what is wrong with the name.
///
/// ```
/// use semgraph::dataset::check_sequence_name;
/// assert!(check_sequence_name("08").is_ok());
/// assert!(check_sequence_name("../../x").is_err());
/// assert!(check_sequence_name("").is_err());
/// ```
pub fn check_sequence_name(name: &str) -> Result<()> {
    let allowed = |c: char| c.is_ascii_alphanumeric() || c == '_' || c == '-';
    let reason = if name.is_empty() {
        "is empty"
    } else if name.len() > 64 {
        "is longer than 64 characters"
    } else if !name.chars().all(allowed) {
        "holds a character other than a letter, a digit, `_` or `-` (a sequence is one folder)"
    } else {
        return Ok(());
    };
    Err(Error::invalid(
        format!("sequence `{name}`"),
        format!("the name {reason}"),
    ))
}

/// The frame numbers of the files `NNNNNN.<extension>` in `dir` (six digits or more, as
/// SemanticKITTI names scans, labels and graphs), ascending; other files are not frames.
///
/// # Errors
/// [`Error::Io`] when `dir` cannot be listed.
pub fn frame_files(dir: &Path, extension: &str) -> Result<Vec<usize>> {
    frame_files_of_width(dir, extension, 6)
}

/// The frame numbers of the files `<number>.<extension>` in `dir` whose number is written
/// with `width` digits or more (zero-padded), ascending: SemanticKITTI's six, KITTI-360's ten.
///
/// # Errors
/// [`Error::Io`] when `dir` cannot be listed.
pub(crate) fn frame_files_of_width(
    dir: &Path,
    extension: &str,
    width: usize,
) -> Result<Vec<usize>> {
    let mut frames = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))? {
        let name = entry.map_err(|e| Error::io(dir, e))?.file_name();
        let frame = name
            .to_str()
            .and_then(|n| n.strip_suffix(extension)?.strip_suffix('.'))
            .and_then(|stem| {
                stem.parse::<usize>()
                    .ok()
                    .filter(|n| format!("{n:0width$}") == stem)
            });
        frames.extend(frame);
    }
    frames.sort_unstable();
    Ok(frames)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sequence_name_is_one_folder_of_letters_and_digits() {
        for good in [
            "00",
            "08",
            "kitti360_03",
            "2013_05_28_drive_0000_sync",
            "a-b",
        ] {
            assert!(check_sequence_name(good).is_ok(), "{good}");
        }
        for bad in [
            "",
            "/abs/path",
            "../../x",
            "..",
            ".",
            "0 0",
            "a/b",
            "00\n",
            "é",
        ] {
            let err = check_sequence_name(bad).unwrap_err().to_string();
            assert!(err.starts_with(&format!("sequence `{bad}`")), "{err}");
        }
        assert!(check_sequence_name(&"9".repeat(65)).is_err());
    }

    #[test]
    fn only_files_named_as_velodyne_names_them_are_frames() {
        let dir = tempfile::tempdir().unwrap();
        let sequence = SequenceDir::new(dir.path(), "08");
        let velodyne = sequence.root.join("velodyne");
        std::fs::create_dir_all(&velodyne).unwrap();
        for name in [
            "000007.bin",
            "000001.bin",
            "1.bin",
            "0000002.bin",
            "000003.bin.tmp",
            "notes.txt",
            "1234567.bin",
        ] {
            std::fs::write(velodyne.join(name), b"").unwrap();
        }
        assert_eq!(sequence.frames().unwrap(), vec![1, 7, 1_234_567]);
    }
}
