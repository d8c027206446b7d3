//! Where raw scores go, and how a method's scores on a sequence are made once: under the
//! published lists `OUT/scores/<method>/<sequence>.csv`, under SSC's protocol
//! `OUT/scores-ssc/...`, and the retrieval run's candidates `OUT/retrieval/...`; a method
//! named by its detector and the graph set (or perturbation) it ran on.

use super::graph_sets::GraphSet;
use super::log::RunLog;
use super::prepare::PreparedSequence;
use semeval::retrieval::{RetrievalProtocol, Retrieved, write_retrieved};
use semeval::{ScoredPair, pair_frames, read_scores, write_scores};
use semgraph::pairs::LabelledPair;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The pair lists a run scores.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum PairList {
    /// The paper's protocol: SG_PR's published lists, or lists generated as they are
    /// (every revisit, each frame with itself included, as many non-revisits).
    Published,
    /// SSC's protocol: revisits more than 50 frames apart, 100 non-revisits each.
    Ssc,
    /// A training or validation sequence's true revisits, as many non-revisits
    /// (`OUT/pairs/revisits/NN.txt`).
    Revisits,
}

impl PairList {
    /// The folder of its scores under `OUT/`.
    pub fn dir_name(self) -> &'static str {
        match self {
            PairList::Published => "scores",
            PairList::Ssc => "scores-ssc",
            PairList::Revisits => "scores-revisits",
        }
    }
}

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

/// `OUT/<scores|scores-ssc>/<method>/<sequence>.csv`.
pub fn scores_path(out: &Path, list: PairList, method: &str, sequence: &str) -> PathBuf {
    out.join(list.dir_name())
        .join(method)
        .join(format!("{sequence}.csv"))
}

/// `OUT/retrieval/<method>/<sequence>.csv`.
pub fn retrieval_path(out: &Path, method: &str, sequence: &str) -> PathBuf {
    out.join("retrieval")
        .join(method)
        .join(format!("{sequence}.csv"))
}

/// The scores of `method` on `sequence`'s published list: read back when the file is
/// there, else computed by `compute` and written (atomically). Returns them and whether
/// they were reused.
///
/// # Errors
/// The reader's or writer's error naming the file; `compute`'s error.
pub fn scores_or(
    out: &Path,
    method: &str,
    sequence: &str,
    compute: impl FnOnce() -> anyhow::Result<Vec<ScoredPair>>,
) -> anyhow::Result<(Vec<ScoredPair>, bool)> {
    let path = scores_path(out, PairList::Published, method, sequence);
    if path.is_file() {
        return Ok((read_scores(&path)?, true));
    }
    let scored = compute()?;
    write_scores(&path, &scored)?;
    Ok((scored, false))
}

/// A detector with a cache of one sequence's frames (descriptors, graph vectors): it
/// scores pairs of cached frames, and runs the retrieval protocol over all of them.
pub trait CachedDetector {
    /// Scores `pairs` (higher: more alike), in order; `source` names them in errors.
    ///
    /// # Errors
    /// A pair naming a frame that is not cached; the detector's errors.
    fn score_pairs(&self, source: &str, pairs: &[LabelledPair]) -> anyhow::Result<Vec<f64>>;

    /// Every cached frame queries its stored frames under `protocol`.
    ///
    /// # Errors
    /// The detector's errors.
    fn retrieve(
        &self,
        source: &str,
        protocol: &RetrievalProtocol,
    ) -> anyhow::Result<Vec<Retrieved>>;
}

/// [`score_sequence`], timed and recorded in `log` as the `score` of `METHOD NN`.
///
/// # Errors
/// As [`score_sequence`]; the log's writer errors.
pub fn score_and_log<D: CachedDetector>(
    log: &RunLog,
    out: &Path,
    method: &str,
    sequence: &PreparedSequence,
    true_loops: bool,
    build: impl FnOnce(&[usize]) -> anyhow::Result<D>,
) -> anyhow::Result<()> {
    let started = Instant::now();
    let reused = score_sequence(out, method, sequence, true_loops, build)?;
    log.record(
        "score",
        &format!("{method} {}", sequence.name),
        started.elapsed().as_secs_f64(),
        reused,
        serde_json::Value::Null,
    )?;
    Ok(())
}

/// Writes every missing output of `method` on `sequence`: its published list's scores,
/// and with `true_loops` (and a test sequence) its SSC-protocol scores and its retrieval
/// run. The detector's cache is built once, by `build(frames)`, over the frames the missing
/// outputs use (every frame of the sequence when the retrieval run is missing). Returns
/// whether every output was already there.
///
/// # Errors
/// `build`'s and the detector's errors; the writer's errors naming the file.
pub fn score_sequence<D: CachedDetector>(
    out: &Path,
    method: &str,
    sequence: &PreparedSequence,
    true_loops: bool,
    build: impl FnOnce(&[usize]) -> anyhow::Result<D>,
) -> anyhow::Result<bool> {
    let name = &sequence.name;
    let published = scores_path(out, PairList::Published, method, name);
    let ssc = sequence
        .ssc_pairs
        .as_ref()
        .filter(|_| true_loops)
        .map(|set| (scores_path(out, PairList::Ssc, method, name), set));
    let retrieval =
        (true_loops && sequence.ssc_pairs.is_some()).then(|| retrieval_path(out, method, name));
    let need_published = !published.is_file();
    let need_ssc = ssc.as_ref().filter(|(path, _)| !path.is_file());
    let need_retrieval = retrieval.as_ref().filter(|path| !path.is_file());
    if !need_published && need_ssc.is_none() && need_retrieval.is_none() {
        return Ok(true);
    }
    let frames = if need_retrieval.is_some() {
        sequence.frames.clone()
    } else {
        let mut pairs: Vec<LabelledPair> = Vec::new();
        if need_published {
            pairs.extend(&sequence.pairs.pairs);
        }
        if let Some((_, set)) = need_ssc {
            pairs.extend(&set.pairs);
        }
        pair_frames(&pairs)
    };
    let detector = build(&frames)?;
    let write_pairs = |path: &Path, source: &str, pairs: &[LabelledPair]| -> anyhow::Result<()> {
        let scores = detector.score_pairs(source, pairs)?;
        write_scores(path, &ScoredPair::zip(source, pairs, &scores)?)?;
        Ok(())
    };
    if need_published {
        write_pairs(&published, &sequence.source, &sequence.pairs.pairs)?;
    }
    if let Some((path, set)) = need_ssc {
        write_pairs(
            path,
            &format!("{} (SSC's pairs)", sequence.source),
            &set.pairs,
        )?;
    }
    if let Some(path) = need_retrieval {
        let retrieved = detector.retrieve(name, &RetrievalProtocol::default())?;
        write_retrieved(path, &retrieved)?;
    }
    Ok(false)
}
