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

/// The frame numbers of the files `NNNNNN.<extension>` in `dir` (six digits or more, as
/// SemanticKITTI names scans, labels and graphs), ascending; other files are not frames.
///
/// # Errors
/// [`Error::Io`] when `dir` cannot be listed.
pub fn frame_files(dir: &Path, extension: &str) -> Result<Vec<usize>> {
    let mut frames = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))? {
        let name = entry.map_err(|e| Error::io(dir, e))?.file_name();
        let frame = name
            .to_str()
            .and_then(|n| n.strip_suffix(extension)?.strip_suffix('.'))
            .and_then(|stem| {
                stem.parse::<usize>()
                    .ok()
                    .filter(|n| format!("{n:06}") == stem)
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
