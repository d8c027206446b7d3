//! Graphs for a whole sequence: parallel, resumable, with a progress callback.

use crate::dataset::SequenceDir;
use crate::graph_builder::{GraphConfig, build_graph};
use crate::graph_file::write_graph;
use crate::settings::{check_or_record, file_fingerprint};
use crate::{Error, Result};
use rayon::prelude::*;
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// What [`build_sequence_graphs`] did.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct BatchReport {
    /// Graphs written by this run.
    pub written: usize,
    /// Frames skipped because their graph file already existed.
    pub skipped: usize,
    /// Points dropped for non-finite coordinates, over all frames written.
    pub dropped_non_finite: usize,
    /// Frames written whose labels are all raw ids the class map does not know (so their
    /// graphs are empty: a label folder of another dataset, or of another class map),
    /// ascending.
    pub unknown_label_frames: Vec<usize>,
}

/// Name of the settings record of a graph folder, `OUT/NN/semgraph.json`.
pub const GRAPH_SETTINGS_FILE: &str = "semgraph.json";

/// What a sequence's graph folder was built from and with: its settings record (see
/// [`crate::settings`]).
#[derive(Serialize)]
struct GraphFolderSettings<'a> {
    /// The sequence folder the scans come from, absolute.
    scans: PathBuf,
    /// Its label folder.
    labels: &'a str,
    /// A fingerprint of its `poses.txt` (the poses stored in the graphs).
    poses: Option<String>,
    /// A fingerprint of its `semsim.json`, when it was simulated (seed, sensor, phenomena).
    simulation: Option<String>,
    /// The graph builder's settings.
    graph: &'a GraphConfig,
    /// What else shaped the graphs (a perturbation of the scans and its seed).
    #[serde(skip_serializing_if = "Option::is_none")]
    variant: Option<&'a str>,
}

/// Checks the settings record of the graph folder `dir` (`dir/semgraph.json`) against
/// graphs of `sequence` built with `config` and `variant` (what else shapes them, such as a
/// perturbation of the scans and its seed; `None` for plain graphs), or writes the record
/// when the folder has none (see [`crate::settings::check_or_record`]). The check of every
/// run that adds graphs to a folder: [`build_sequence_graphs`] and a reproduction's graph
/// sets.
///
/// # Errors
/// [`Error::OtherSettings`] naming the record and the first setting that differs;
/// [`Error::Io`] when the sequence folder or a fingerprinted file cannot be read, or the
/// record cannot be written.
pub fn check_graph_folder(
    dir: &Path,
    sequence: &SequenceDir,
    config: &GraphConfig,
    variant: Option<&str>,
) -> Result<()> {
    let settings = GraphFolderSettings {
        scans: std::fs::canonicalize(&sequence.root).map_err(|e| Error::io(&sequence.root, e))?,
        labels: &sequence.labels_dir,
        poses: file_fingerprint(&sequence.poses())?,
        simulation: file_fingerprint(&sequence.root.join("semsim.json"))?,
        graph: config,
        variant,
    };
    check_or_record(&dir.join(GRAPH_SETTINGS_FILE), &settings)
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
/// atomically, so an existing file is complete), provided the folder was built from the
/// same sequence with the same settings: `OUT/NN/semgraph.json` records them (the scans'
/// folder, fingerprints of its poses and simulation settings, the class map, the edge
/// distance, the descriptor), and a run with others is refused. The run holds `out`'s lock
/// ([`crate::lock_output`]): a second run into the same folder is refused while it works.
/// `progress` is called once per frame.
///
/// # Errors
/// [`Error::Invalid`] for a sequence name that is not one folder
/// ([`crate::dataset::check_sequence_name`]) or naming `out` when another run holds it;
/// [`Error::OtherSettings`] naming the record when the folder was built with other
/// settings; the first error of any frame (reading the scan, labels, poses, or writing),
/// naming the file.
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
    check_graph_folder(&out.join(name), sequence, config, None)?;
    let unknown_label_frames = Mutex::new(Vec::new());
    let tally = for_each_frame(&frames, jobs, progress, |frame| {
        let path = graph_path(out, name, frame);
        if path.exists() {
            return Ok(None);
        }
        let scan = sequence.read_frame(frame)?;
        let map = &config.class_map;
        if !scan.labels.is_empty() && !scan.labels.iter().any(|l| map.is_known(l.semantic())) {
            unknown_label_frames
                .lock()
                .unwrap_or_else(|poisoned| poisoned.into_inner())
                .push(frame);
        }
        let graph = build_graph(&scan, config, Some(poses[frame]));
        write_graph(&path, &graph)?;
        Ok(Some(scan.dropped_non_finite))
    })?;
    let mut unknown_label_frames = unknown_label_frames
        .into_inner()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    unknown_label_frames.sort_unstable();
    Ok(BatchReport {
        written: tally.done,
        skipped: tally.skipped,
        dropped_non_finite: tally.sum,
        unknown_label_frames,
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
