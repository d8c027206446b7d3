//! Scan Context / ISC on a whole sequence: the descriptor of every frame a pair list uses,
//! computed once in parallel from the scans, then every pair scored from the cache.

use crate::pair_frames::{check_pair_frames, missing_frame, pair_frames};
use crate::scan_context::{ScanContext, ScanContextConfig};
use crate::{Error, Result};
use rayon::prelude::*;
use semgraph::dataset::SequenceDir;
use semgraph::pairs::LabelledPair;
use semgraph::robustness::Perturbation;
use semgraph::{Label, LabelledScan, Scan};
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Descriptors by frame.
pub type Descriptors = BTreeMap<usize, ScanContext>;

/// The seed of frame `frame`'s random draws in a run seeded with `seed` (the same for the
/// descriptors and the graphs, so both see the same perturbation of a scan).
pub fn frame_seed(seed: u64, frame: usize) -> u64 {
    seed ^ (frame as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15)
}

/// How the descriptors of a sequence are computed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DescribeOptions {
    /// The descriptor.
    pub config: ScanContextConfig,
    /// Applied to every scan first (a robustness experiment), drawn for each frame from
    /// [`frame_seed`]`(seed, frame)`.
    pub perturbation: Option<Perturbation>,
    /// Seed of the perturbations.
    pub seed: u64,
    /// Worker threads (0: all cores).
    pub jobs: usize,
}

impl DescribeOptions {
    /// The descriptor `config` on the scans as they are, on all cores.
    pub fn new(config: ScanContextConfig) -> DescribeOptions {
        DescribeOptions {
            config,
            perturbation: None,
            seed: 0,
            jobs: 0,
        }
    }
}

/// Reads the scan of every frame of `pairs` from `sequence` (perturbed as `options` say) and
/// computes its descriptor, in parallel, calling `progress(done, total)` once per frame
/// (frames described so far, frames to describe). `source` names the pair list in errors.
///
/// # Errors
/// [`Error::MissingFrame`] naming the pair list, the pair and the scan file when a scan does
/// not exist (checked before any work); the scan reader's errors naming the file;
/// [`Error::Config`] for a grid that cannot hold points or a thread pool that cannot start.
pub fn describe_pair_frames(
    sequence: &SequenceDir,
    source: &str,
    pairs: &[LabelledPair],
    options: &DescribeOptions,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Descriptors> {
    options.config.validate()?;
    check_pair_frames(source, pairs, |frame| {
        let path = sequence.velodyne(frame);
        (!path.is_file()).then(|| format!("{} does not exist", path.display()))
    })?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(options.jobs)
        .build()
        .map_err(|e| Error::Config(format!("thread pool: {e}")))?;
    let frames = pair_frames(pairs);
    let done = AtomicUsize::new(0);
    let described: Result<Vec<(usize, ScanContext)>> = pool.install(|| {
        frames
            .par_iter()
            .map(|&frame| {
                let scan = read_scan(sequence, frame, options)?;
                let descriptor = ScanContext::new(&scan.xyz, &scan.remission, &options.config)?;
                progress(done.fetch_add(1, Ordering::Relaxed) + 1, frames.len());
                Ok((frame, descriptor))
            })
            .collect()
    });
    Ok(described?.into_iter().collect())
}

/// The scan of `frame`, perturbed as `options` say.
fn read_scan(sequence: &SequenceDir, frame: usize, options: &DescribeOptions) -> Result<Scan> {
    let scan = Scan::read(&sequence.velodyne(frame))?;
    let Some(perturbation) = options.perturbation else {
        return Ok(scan);
    };
    // The perturbations work on labelled scans; the descriptors need no labels.
    let labels = vec![Label::default(); scan.len()];
    let mut labelled = LabelledScan {
        scan,
        labels,
        dropped_non_finite: 0,
    };
    perturbation.apply(&mut labelled, frame_seed(options.seed, frame));
    Ok(labelled.scan)
}

/// Scores every pair from cached descriptors (similarity: higher is more alike), in parallel,
/// in pair order.
///
/// # Errors
/// [`Error::MissingFrame`] when a frame has no descriptor; [`Error::Config`] when two
/// descriptors differ in grid.
pub fn score_descriptor_pairs(
    source: &str,
    descriptors: &Descriptors,
    pairs: &[LabelledPair],
) -> Result<Vec<f64>> {
    let get = |p: &LabelledPair, frame: usize| {
        descriptors
            .get(&frame)
            .ok_or_else(|| missing_frame(source, p, frame, "it has no descriptor".into()))
    };
    let scores: Vec<Result<f64>> = pairs
        .par_iter()
        .map(|p| get(p, p.i)?.similarity(get(p, p.j)?))
        .collect();
    // In pair order, so that an error names the first such pair.
    scores.into_iter().collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pair(i: usize, j: usize, positive: bool) -> LabelledPair {
        LabelledPair {
            i,
            j,
            positive,
            distance: 0.0,
        }
    }

    /// Writes a scan of a wall at `x` metres on flat ground (1.73 m below the sensor, out
    /// to 30 m, so every sector has points, as in a real scan) as frame `frame`.
    fn write_wall(sequence: &SequenceDir, frame: usize, x: f32) {
        let mut xyz: Vec<[f32; 3]> = (0..400)
            .map(|k| [x, -20.0 + 0.1 * k as f32, -2.0 + (k % 7) as f32])
            .collect();
        xyz.extend((0..3600).map(|k| {
            let (r, a) = (3.0 + (k % 27) as f32, (k as f32 * 0.1).to_radians());
            [r * a.cos(), r * a.sin(), -1.73]
        }));
        let scan = Scan {
            remission: vec![0.4; xyz.len()],
            xyz,
        };
        scan.write(&sequence.velodyne(frame)).unwrap();
    }

    #[test]
    fn a_sequence_is_described_once_per_frame_and_scored_in_pair_order() {
        let dir = tempfile::tempdir().unwrap();
        let sequence = SequenceDir::new(dir.path(), "00");
        write_wall(&sequence, 0, 10.0);
        write_wall(&sequence, 1, 10.5);
        write_wall(&sequence, 2, -30.0);
        let pairs = [pair(0, 1, true), pair(0, 2, false), pair(1, 1, true)];
        let calls = std::sync::atomic::AtomicUsize::new(0);
        let options = DescribeOptions {
            jobs: 2,
            ..DescribeOptions::new(ScanContextConfig::scan_context())
        };
        let descriptors =
            describe_pair_frames(&sequence, "p.txt", &pairs, &options, &|done, total| {
                assert!((1..=3).contains(&done) && total == 3, "{done} of {total}");
                calls.fetch_add(1, Ordering::Relaxed);
            })
            .unwrap();
        assert_eq!(calls.into_inner(), 3);
        let scores = score_descriptor_pairs("p.txt", &descriptors, &pairs).unwrap();
        assert_eq!(scores[2], 1.0);
        assert!(scores[0] > scores[1], "{scores:?}");

        let err = describe_pair_frames(
            &sequence,
            "p.txt",
            &[pair(0, 5, false)],
            &options,
            &|_, _| {},
        )
        .unwrap_err();
        assert!(matches!(err, Error::MissingFrame { frame: 5, .. }), "{err}");
        assert!(
            err.to_string().contains("000005.bin does not exist"),
            "{err}"
        );
        let err = score_descriptor_pairs("p.txt", &descriptors, &[pair(4, 0, true)]).unwrap_err();
        assert!(matches!(err, Error::MissingFrame { frame: 4, .. }), "{err}");
    }

    /// Sectors whose every bin is empty.
    fn empty_sectors(sc: &ScanContext) -> usize {
        (0..sc.sectors())
            .filter(|&s| (0..sc.rings()).all(|r| sc.bin(r, s) == 0.0))
            .count()
    }

    #[test]
    fn perturbations_are_applied_per_frame_and_seeded() {
        let dir = tempfile::tempdir().unwrap();
        let sequence = SequenceDir::new(dir.path(), "00");
        write_wall(&sequence, 0, 10.0);
        write_wall(&sequence, 1, 10.0);
        let pairs = [pair(0, 1, true)];
        let describe = |perturbation, seed| {
            let options = DescribeOptions {
                perturbation,
                seed,
                ..DescribeOptions::new(ScanContextConfig::scan_context())
            };
            describe_pair_frames(&sequence, "p.txt", &pairs, &options, &|_, _| {}).unwrap()
        };
        let plain = describe(None, 0);
        assert_eq!(empty_sectors(&plain[&0]), 0);
        // A 30 degree window removed: 4 or 5 of the 6-degree sectors are left empty,
        // elsewhere in each frame.
        let occluded = describe(Some(Perturbation::PAPER_OCCLUSION), 3);
        for frame in [0, 1] {
            let empty = empty_sectors(&occluded[&frame]);
            assert!(
                (4..=5).contains(&empty),
                "frame {frame}: {empty} empty sectors"
            );
        }
        assert_ne!(occluded[&0], occluded[&1]);
        assert_eq!(describe(Some(Perturbation::PAPER_OCCLUSION), 3), occluded);
        // A yaw moves the wall to other sectors.
        let rotated = describe(Some(Perturbation::PAPER_ROTATION), 3);
        assert_ne!(rotated[&0], plain[&0]);
    }
}
