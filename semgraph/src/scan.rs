//! LiDAR scans in the KITTI `.bin` format: little-endian `f32` records of x, y, z, remission.

use crate::io::write_atomic;
use crate::labels::{Label, read_labels};
use crate::math::is_finite_point;
use crate::{Error, Result};
use std::io::Read;
use std::path::Path;

/// Bytes per point record in a `.bin` file.
pub const POINT_RECORD_BYTES: usize = 16;

/// The most points a scan may hold: 2^24 = 16,777,216, a 256 MiB `.bin` file, 140 times a
/// KITTI HDL-64 scan (about 120,000 points). A larger file is refused by its size, before it
/// is read, so that a scan in memory takes at most 256 MiB (16 bytes a point).
pub const MAX_SCAN_POINTS: usize = 1 << 24;

/// Points read from a `.bin` file at a time.
const CHUNK_POINTS: usize = 1 << 14;

/// The number of points of a `.bin` file of `len` bytes.
///
/// # Errors
/// [`Error::BinarySize`] when `len` is not a multiple of 16, [`Error::ScanTooLarge`] when the
/// file holds more than [`MAX_SCAN_POINTS`].
fn point_count(path: &Path, len: u64) -> Result<usize> {
    let record = POINT_RECORD_BYTES as u64;
    if !len.is_multiple_of(record) {
        return Err(Error::BinarySize {
            path: path.into(),
            len,
            record: POINT_RECORD_BYTES,
        });
    }
    let points = len / record;
    usize::try_from(points)
        .ok()
        .filter(|&n| n <= MAX_SCAN_POINTS)
        .ok_or_else(|| Error::ScanTooLarge {
            path: path.into(),
            points,
            max: MAX_SCAN_POINTS,
        })
}

/// A LiDAR scan in the sensor frame, stored as parallel arrays.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Scan {
    /// Point coordinates in metres.
    pub xyz: Vec<[f32; 3]>,
    /// Remission (reflectance) per point, usually in `[0, 1]`.
    pub remission: Vec<f32>,
}

/// A scan with one semantic/instance label per point.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LabelledScan {
    /// The points.
    pub scan: Scan,
    /// One label per point of `scan`.
    pub labels: Vec<Label>,
    /// Points dropped on reading because a coordinate was NaN or infinite.
    pub dropped_non_finite: usize,
}

impl Scan {
    /// Number of points.
    pub fn len(&self) -> usize {
        self.xyz.len()
    }

    /// Whether the scan has no points.
    pub fn is_empty(&self) -> bool {
        self.xyz.is_empty()
    }

    /// An empty scan with room for `points`.
    fn with_capacity(points: usize) -> Scan {
        Scan {
            xyz: Vec::with_capacity(points),
            remission: Vec::with_capacity(points),
        }
    }

    /// Appends the points of whole 16-byte records.
    fn push_records(&mut self, bytes: &[u8]) {
        for record in bytes.chunks_exact(POINT_RECORD_BYTES) {
            let field = |k: usize| {
                f32::from_le_bytes([
                    record[4 * k],
                    record[4 * k + 1],
                    record[4 * k + 2],
                    record[4 * k + 3],
                ])
            };
            self.xyz.push([field(0), field(1), field(2)]);
            self.remission.push(field(3));
        }
    }

    /// Parses the bytes of a `.bin` file; `path` only names the source in errors.
    ///
    /// Points are kept as they are, non-finite ones included (see [`LabelledScan::read`]).
    ///
    /// # Errors
    /// [`Error::BinarySize`] when the size is not a multiple of 16 bytes,
    /// [`Error::ScanTooLarge`] beyond [`MAX_SCAN_POINTS`].
    pub fn from_bytes(path: &Path, bytes: &[u8]) -> Result<Scan> {
        let mut scan = Scan::with_capacity(point_count(path, bytes.len() as u64)?);
        scan.push_records(bytes);
        Ok(scan)
    }

    /// Reads a `.bin` file, keeping every point. The file's size is checked first (a file of
    /// more than [`MAX_SCAN_POINTS`] is not read), then it is read in chunks straight into
    /// the scan's arrays: 16 bytes of memory a point.
    ///
    /// # Errors
    /// [`Error::Io`], [`Error::NotAFile`] (a FIFO, a folder), [`Error::BinarySize`] or
    /// [`Error::ScanTooLarge`], naming the file.
    pub fn read(path: &Path) -> Result<Scan> {
        let mut file = crate::io::open_regular(path)?;
        let len = file.metadata().map_err(|e| Error::io(path, e))?.len();
        let points = point_count(path, len)?;
        let mut scan = Scan::with_capacity(points);
        let mut chunk = vec![0u8; CHUNK_POINTS.min(points) * POINT_RECORD_BYTES];
        while scan.len() < points {
            let n = CHUNK_POINTS.min(points - scan.len()) * POINT_RECORD_BYTES;
            file.read_exact(&mut chunk[..n])
                .map_err(|e| Error::io(path, e))?;
            scan.push_records(&chunk[..n]);
        }
        Ok(scan)
    }

    /// Serialises the scan in the `.bin` format.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut bytes = Vec::with_capacity(self.len() * POINT_RECORD_BYTES);
        for (p, r) in self.xyz.iter().zip(&self.remission) {
            for v in [p[0], p[1], p[2], *r] {
                bytes.extend_from_slice(&v.to_le_bytes());
            }
        }
        bytes
    }

    /// Writes the scan as a `.bin` file (atomically).
    ///
    /// # Errors
    /// [`Error::Io`] naming the file; [`Error::Invalid`] when `remission` and `xyz` differ
    /// in length.
    pub fn write(&self, path: &Path) -> Result<()> {
        if self.remission.len() != self.xyz.len() {
            return Err(Error::invalid(
                path.display().to_string(),
                format!(
                    "{} remissions for {} points",
                    self.remission.len(),
                    self.xyz.len()
                ),
            ));
        }
        write_atomic(path, &self.to_bytes())
    }
}

impl LabelledScan {
    /// Reads a scan and its labels, dropping points with a NaN or infinite coordinate
    /// (together with their labels) and counting them in `dropped_non_finite`.
    ///
    /// The label file's size is checked against the scan before it is read, so a label file
    /// of the wrong size (even one of gigabytes) is refused without being loaded.
    ///
    /// # Errors
    /// [`Error::Io`], [`Error::BinarySize`] for either file, and [`Error::LabelCount`] when
    /// the label file does not have exactly one label per point.
    pub fn read(bin: &Path, label: &Path) -> Result<LabelledScan> {
        let scan = Scan::read(bin)?;
        let size = crate::io::open_regular(label)?
            .metadata()
            .map_err(|e| Error::io(label, e))?
            .len();
        if !size.is_multiple_of(4) {
            return Err(Error::BinarySize {
                path: label.into(),
                len: size,
                record: 4,
            });
        }
        if size / 4 != scan.len() as u64 {
            return Err(Error::LabelCount {
                path: label.into(),
                labels: usize::try_from(size / 4).unwrap_or(usize::MAX),
                points: scan.len(),
            });
        }
        let labels = read_labels(label)?;
        LabelledScan::new(scan, labels, label)
    }

    /// Pairs a scan with its labels, dropping non-finite points; `label_path` names the
    /// labels in errors.
    ///
    /// # Errors
    /// [`Error::LabelCount`] when the counts differ.
    pub fn new(scan: Scan, labels: Vec<Label>, label_path: &Path) -> Result<LabelledScan> {
        if labels.len() != scan.len() {
            return Err(Error::LabelCount {
                path: label_path.into(),
                labels: labels.len(),
                points: scan.len(),
            });
        }
        if scan.xyz.iter().all(is_finite_point) {
            return Ok(LabelledScan {
                scan,
                labels,
                dropped_non_finite: 0,
            });
        }
        let mut kept = LabelledScan::default();
        for ((p, r), l) in scan.xyz.iter().zip(&scan.remission).zip(&labels) {
            if is_finite_point(p) {
                kept.scan.xyz.push(*p);
                kept.scan.remission.push(*r);
                kept.labels.push(*l);
            } else {
                kept.dropped_non_finite += 1;
            }
        }
        Ok(kept)
    }

    /// Keeps the points (with their labels and remissions) for which `keep` holds.
    pub fn retain(&mut self, mut keep: impl FnMut(&[f32; 3]) -> bool) {
        let old = std::mem::take(self);
        self.dropped_non_finite = old.dropped_non_finite;
        for ((p, r), l) in old
            .scan
            .xyz
            .into_iter()
            .zip(old.scan.remission)
            .zip(old.labels)
        {
            if keep(&p) {
                self.scan.xyz.push(p);
                self.scan.remission.push(r);
                self.labels.push(l);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bin_round_trips() {
        let scan = Scan {
            xyz: vec![[1.0, -2.0, 3.5], [0.0, 0.25, -7.0]],
            remission: vec![0.5, 1.0],
        };
        let back = Scan::from_bytes(Path::new("x.bin"), &scan.to_bytes()).unwrap();
        assert_eq!(back, scan);
    }

    #[test]
    fn truncated_bin_names_the_file() {
        let err = Scan::from_bytes(Path::new("seq/000001.bin"), &[0u8; 20]).unwrap_err();
        assert!(matches!(
            err,
            Error::BinarySize {
                len: 20,
                record: 16,
                ..
            }
        ));
        assert!(err.to_string().contains("seq/000001.bin"), "{err}");
    }

    #[test]
    fn non_finite_points_are_dropped_and_counted() {
        let scan = Scan {
            xyz: vec![
                [1.0, 1.0, 1.0],
                [f32::NAN, 0.0, 0.0],
                [0.0, f32::INFINITY, 0.0],
                [2.0; 3],
            ],
            remission: vec![0.1, 0.2, 0.3, 0.4],
        };
        let labels = (0..4).map(|i| Label::new(i as u16, 0)).collect();
        let ls = LabelledScan::new(scan, labels, Path::new("l")).unwrap();
        assert_eq!(ls.dropped_non_finite, 2);
        assert_eq!(ls.scan.xyz, vec![[1.0; 3], [2.0; 3]]);
        assert_eq!(ls.scan.remission, vec![0.1, 0.4]);
        assert_eq!(ls.labels, vec![Label::new(0, 0), Label::new(3, 0)]);
    }

    #[test]
    fn label_count_mismatch_is_an_error() {
        let scan = Scan {
            xyz: vec![[0.0; 3]; 3],
            remission: vec![0.0; 3],
        };
        let err =
            LabelledScan::new(scan, vec![Label::new(1, 0)], Path::new("a.label")).unwrap_err();
        assert!(
            matches!(
                err,
                Error::LabelCount {
                    labels: 1,
                    points: 3,
                    ..
                }
            ),
            "{err}"
        );
        assert!(err.to_string().contains("a.label"));
    }
}
