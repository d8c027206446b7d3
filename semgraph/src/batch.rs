//! Graphs for a whole sequence: parallel, resumable, with a progress callback.

use crate::dataset::SequenceDir;
use crate::graph_builder::{GraphConfig, build_graph};
use crate::graph_file::write_graph;
use crate::{Error, Result};
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// What [`build_sequence_graphs`] did.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct BatchReport {
    /// Graphs written by this run.
    pub written: usize,
    /// Frames skipped because their graph file already existed.
    pub skipped: usize,
    /// Points dropped for non-finite coordinates, over all frames written.
    pub dropped_non_finite: usize,
}

/// The graph file of a frame: `OUT/NN/NNNNNN.json`.
pub fn graph_path(out: &Path, sequence: &str, frame: usize) -> PathBuf {
    out.join(sequence).join(format!("{frame:06}.json"))
}

/// The frames of a graph folder (`DIR/NNNNNN.json`), ascending.
///
/// # Errors
/// [`Error::Io`] when the folder cannot be listed.
pub fn graph_frames(dir: &Path) -> Result<Vec<usize>> {
    crate::dataset::frame_files(dir, "json")
}

/// Builds and writes one JSON graph per scan of a sequence into `OUT/NN/NNNNNN.json`, on
/// `jobs` threads (0: all cores). Frames whose file exists are skipped (files are written
/// atomically, so an existing file is complete). The run holds `out`'s lock
/// ([`crate::lock_output`]): a second run into the same folder is refused while it works.
/// `progress` is called once per frame.
///
/// # Errors
/// The first error of any frame (reading the scan, labels, poses, or writing), naming the
/// file; [`Error::Invalid`] naming `out` when another run holds it.
pub fn build_sequence_graphs(
    sequence: &SequenceDir,
    name: &str,
    out: &Path,
    config: &GraphConfig,
    jobs: usize,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<BatchReport> {
    crate::dataset::check_sequence_name(name)?;
    let _lock = crate::lock_output(out)?;
    let frames = sequence.frames()?;
    let poses = sequence.camera_poses()?;
    if poses.len() < frames.last().map_or(0, |f| f + 1) {
        return Err(Error::invalid(
            sequence.poses().display().to_string(),
            format!(
                "{} poses for frames up to {}",
                poses.len(),
                frames.last().copied().unwrap_or(0)
            ),
        ));
    }
    let tally = for_each_frame(&frames, jobs, progress, |frame| {
        let path = graph_path(out, name, frame);
        if path.exists() {
            return Ok(None);
        }
        let scan = sequence.read_frame(frame)?;
        let graph = build_graph(&scan, config, Some(poses[frame]));
        write_graph(&path, &graph)?;
        Ok(Some(scan.dropped_non_finite))
    })?;
    Ok(BatchReport {
        written: tally.done,
        skipped: tally.skipped,
        dropped_non_finite: tally.sum,
    })
}

/// What a resumable per-frame job did (see [`for_each_frame`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FrameTally {
    /// Frames the job processed.
    pub done: usize,
    /// Frames it skipped (their output existed).
    pub skipped: usize,
    /// Sum of the counts the processed frames returned.
    pub sum: usize,
}

/// Runs `job` on every frame on `jobs` threads (0: all cores), calling `progress` once per
/// frame. `job` returns `Some(count)` for a frame it processed and `None` for one it skipped
/// (resuming); the counts are summed.
///
/// # Errors
/// The first error of any frame (all frames are attempted), or an [`Error::Invalid`] when the
/// thread pool cannot be built.
pub fn for_each_frame<E: From<Error> + Send>(
    frames: &[usize],
    jobs: usize,
    progress: &(dyn Fn(usize) + Sync),
    job: impl Fn(usize) -> Result<Option<usize>, E> + Sync,
) -> Result<FrameTally, E> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|e| Error::invalid("--jobs", e.to_string()))?;
    let results: Vec<Result<Option<usize>, E>> = pool.install(|| {
        frames
            .par_iter()
            .map(|&frame| {
                let result = job(frame);
                progress(frame);
                result
            })
            .collect()
    });
    let mut tally = FrameTally::default();
    for r in results {
        match r? {
            Some(count) => {
                tally.done += 1;
                tally.sum += count;
            }
            None => tally.skipped += 1,
        }
    }
    Ok(tally)
}
