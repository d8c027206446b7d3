//! Where raw scores go: `OUT/scores/<method>/<sequence>.csv`, one folder per method, a
//! method named by its detector and the graph set (or perturbation) it ran on.

use super::graph_sets::GraphSet;
use semeval::{ScoredPair, read_scores, write_scores};
use std::path::{Path, PathBuf};

/// The method id of detector `base` (`ours`, `sgpr`, `sc`, `nodes-30`, ...) on `set`:
/// `ours`, `ours-rn`, `ours-rotation`, `ours-occlusion` (the FPFH set adds nothing: its
/// model is named `fpfh`).
pub fn method_id(base: &str, set: GraphSet) -> String {
    match set {
        GraphSet::Clean | GraphSet::Fpfh => base.to_string(),
        GraphSet::Predicted => format!("{base}-rn"),
        GraphSet::Rotation => format!("{base}-rotation"),
        GraphSet::Occlusion => format!("{base}-occlusion"),
    }
}

/// `OUT/scores/<method>/<sequence>.csv`.
pub fn scores_path(out: &Path, method: &str, sequence: &str) -> PathBuf {
    out.join("scores")
        .join(method)
        .join(format!("{sequence}.csv"))
}

/// The scores of `method` on `sequence`: read back when the file is there, else computed by
/// `compute` and written (atomically). Returns them and whether they were reused.
///
/// # Errors
/// The reader's or writer's error naming the file; `compute`'s error.
pub fn scores_or(
    out: &Path,
    method: &str,
    sequence: &str,
    compute: impl FnOnce() -> anyhow::Result<Vec<ScoredPair>>,
) -> anyhow::Result<(Vec<ScoredPair>, bool)> {
    let path = scores_path(out, method, sequence);
    if path.is_file() {
        return Ok((read_scores(&path)?, true));
    }
    let scored = compute()?;
    write_scores(&path, &scored)?;
    Ok((scored, false))
}
