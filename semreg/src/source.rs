//! Where odometry and SLAM get their scans: a SemanticKITTI-layout folder on disk, or
//! anything else that yields labelled scans by frame number (a simulator, a bag reader).

use crate::{Error, Result};
use semgraph::dataset::SequenceDir;
use semgraph::{Label, LabelledScan, Scan};
use std::ops::Range;

/// A sequence of labelled scans, processed in the order of [`ScanSource::frames`].
pub trait ScanSource {
    /// The frame numbers the source holds, ascending.
    fn frames(&self) -> &[usize];

    /// The scan of frame `frame` (one of [`ScanSource::frames`]), in its sensor frame.
    ///
    /// # Errors
    /// Whatever reading or producing the scan fails with (for files, [`Error::Data`] naming
    /// the file).
    fn scan(&self, frame: usize) -> Result<LabelledScan>;
}

/// The scans of a sequence folder (`velodyne/*.bin` and a label folder).
#[derive(Clone, Debug)]
pub struct DatasetScans {
    sequence: SequenceDir,
    frames: Vec<usize>,
    labels: bool,
}

impl DatasetScans {
    /// The frames of `sequence` that have a `.bin` (within `range` when given). With
    /// `need_labels` every frame must have its label file; without, a frame with no label
    /// file gets label 0 on every point (the geometric variant ignores labels).
    ///
    /// # Errors
    /// [`Error::Data`] when the folder cannot be listed or the first frame's label file is
    /// missing or unreadable; [`Error::Invalid`] when no frame is left.
    pub fn new(
        sequence: SequenceDir,
        range: Option<Range<usize>>,
        need_labels: bool,
    ) -> Result<DatasetScans> {
        let frames: Vec<usize> = sequence
            .frames()?
            .into_iter()
            .filter(|f| range.as_ref().is_none_or(|r| r.contains(f)))
            .collect();
        let Some(&first) = frames.first() else {
            return Err(Error::invalid(
                sequence.root.join("velodyne").display().to_string(),
                "no scans to process",
            ));
        };
        if need_labels {
            // Fail before a long run, not at its first frame without labels.
            if let Some(&missing) = frames.iter().find(|&&f| !sequence.labels(f).is_file()) {
                return Err(Error::invalid(
                    sequence.labels(missing).display().to_string(),
                    "label file missing (semantic registration needs labels)",
                ));
            }
            semgraph::labels::read_labels(&sequence.labels(first))?;
        }
        Ok(DatasetScans {
            sequence,
            frames,
            labels: need_labels,
        })
    }

    /// The sequence folder.
    pub fn sequence(&self) -> &SequenceDir {
        &self.sequence
    }
}

impl ScanSource for DatasetScans {
    fn frames(&self) -> &[usize] {
        &self.frames
    }

    fn scan(&self, frame: usize) -> Result<LabelledScan> {
        let (bin, label) = (self.sequence.velodyne(frame), self.sequence.labels(frame));
        if self.labels || label.is_file() {
            return Ok(LabelledScan::read(&bin, &label)?);
        }
        let scan = Scan::read(&bin)?;
        let labels = vec![Label::default(); scan.len()];
        Ok(LabelledScan::new(scan, labels, &label)?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use semgraph::labels::write_labels;

    fn write_frame(dir: &SequenceDir, frame: usize, labels: bool) {
        let scan = Scan {
            xyz: vec![[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]],
            remission: vec![0.1, 0.2],
        };
        std::fs::create_dir_all(dir.root.join("velodyne")).unwrap();
        scan.write(&dir.velodyne(frame)).unwrap();
        if labels {
            std::fs::create_dir_all(dir.root.join("labels")).unwrap();
            write_labels(&dir.labels(frame), &[Label::new(50, 0), Label::new(40, 0)]).unwrap();
        }
    }

    #[test]
    fn frames_in_range_with_and_without_labels() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = SequenceDir::new(tmp.path(), "00");
        for frame in 0..4 {
            write_frame(&dir, frame, frame != 2);
        }
        let all = DatasetScans::new(dir.clone(), None, false).unwrap();
        assert_eq!(all.frames(), &[0, 1, 2, 3]);
        assert_eq!(all.scan(1).unwrap().labels[0], Label::new(50, 0));
        assert_eq!(all.scan(2).unwrap().labels, vec![Label::default(); 2]);
        let some = DatasetScans::new(dir.clone(), Some(0..2), true).unwrap();
        assert_eq!(some.frames(), &[0, 1]);
        let err = DatasetScans::new(dir.clone(), None, true).unwrap_err();
        assert!(err.to_string().contains("000002.label"), "{err}");
        let err = DatasetScans::new(dir, Some(10..20), false).unwrap_err();
        assert!(err.to_string().contains("no scans"), "{err}");
    }
}
