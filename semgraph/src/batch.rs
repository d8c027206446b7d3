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

/// Builds and writes one JSON graph per scan of a sequence into `OUT/NN/NNNNNN.json`, on
/// `jobs` threads (0: all cores). Frames whose file exists are skipped (files are written
/// atomically, so an existing file is complete). `progress` is called once per frame.
///
/// # Errors
/// The first error of any frame (reading the scan, labels, poses, or writing), naming the file.
pub fn build_sequence_graphs(
    sequence: &SequenceDir,
    name: &str,
    out: &Path,
    config: &GraphConfig,
    jobs: usize,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<BatchReport> {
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
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|e| Error::invalid("--jobs", e.to_string()))?;
    let results: Vec<Result<Option<usize>>> = pool.install(|| {
        frames
            .par_iter()
            .map(|&frame| {
                let path = graph_path(out, name, frame);
                let result = if path.exists() {
                    Ok(None)
                } else {
                    sequence.read_frame(frame).and_then(|scan| {
                        let graph = build_graph(&scan, config, Some(poses[frame]));
                        write_graph(&path, &graph).map(|()| Some(scan.dropped_non_finite))
                    })
                };
                progress(frame);
                result
            })
            .collect()
    });
    let mut report = BatchReport::default();
    for r in results {
        match r? {
            Some(dropped) => {
                report.written += 1;
                report.dropped_non_finite += dropped;
            }
            None => report.skipped += 1,
        }
    }
    Ok(report)
}
