//! Regression tests of issue 28 ("Hardening, round 2"): the defects found by trying about
//! 150 malformed inputs, a file per defect, each starting with what it guards. Every case
//! fails on c0863e5 (a panic, a hang, a success, or output left behind) and passes now;
//! FUZZING.md's broken-input table lists them with their messages.

mod cluster_tolerance;
mod f32_range;
mod flag_ranges;
mod minor;
mod model_sizes;
mod partial_outputs;
mod pth_integrity;
mod rotations;
mod sequence_names;
mod special_files;
mod stale_graphs;

use crate::common::path_str as s;
use crate::common::{Scratch, files_under, xtask_fails};
use std::path::{Path, PathBuf};

/// `graphs` on the scratch dataset's sequence `00`, written to `out` in the folder.
fn graphs_args(sc: &Scratch, out: &str) -> Vec<String> {
    crate::common::graphs_args(&sc.at("data"), &sc.at(out))
}

fn args(words: &[&str]) -> Vec<String> {
    words.iter().map(|w| w.to_string()).collect()
}

/// `score` of the paper's model from `checkpoint` on the pairs file `pairs`, to `out`.
fn score_args(checkpoint: &str, pairs: &str, out: &Path) -> Vec<String> {
    let out = s(out);
    args(&[
        "score",
        "--model",
        "slc",
        "--checkpoint",
        checkpoint,
        "--pairs",
        pairs,
        "--out",
        &out,
    ])
}

/// Runs xtask with `args`, expecting success; returns its output.
fn succeeds(args: &[String]) -> std::process::Output {
    crate::common::xtask(&args.iter().map(String::as_str).collect::<Vec<_>>())
}

/// Runs `args`, expecting a refusal (not a panic) whose stderr holds every one of
/// `expected`, and nothing written at `out` (no file under it); returns the exit code.
fn refused(args: &[String], expected: &[&str], out: &Path) -> i32 {
    let (code, err) = xtask_fails(args);
    for e in expected {
        assert!(err.contains(e), "{args:?}: `{e}` not in:\n{err}");
    }
    let left: Vec<PathBuf> = files_under(out)
        .into_iter()
        .filter(|f| !f.ends_with(semgraph::LOCK_FILE))
        .collect();
    assert!(left.is_empty(), "{args:?} left {left:?}");
    assert!(
        out.is_dir() || !out.exists(),
        "{args:?} wrote {}",
        out.display()
    );
    code
}

/// Runs `args`, expecting clap to refuse the value of `flag` (exit code 2, the flag named).
fn flag_refused(args: &[String], flag: &str, out: &Path) {
    let code = refused(args, &[flag, "invalid value"], out);
    assert_eq!(code, 2, "{args:?}: a parse-time refusal exits with 2");
}

/// The released checkpoint `name` of `../shared`, or `None` (with a message) without it.
fn shared_checkpoint(name: &str) -> Option<PathBuf> {
    semgraph::shared::shared_path_for_test(&format!("reference/checkpoints/{name}"))
}

/// A `score` pairs file of one pair of small graphs, the first with `graph_1`'s JSON fields.
fn pairs_json(graph_1: &str) -> String {
    let good = r#""nodes": [0, 5], "centers": [[1, 2, 3], [4, 5, 6]], "edges": [[0, 1]], "weights": [0.5]"#;
    format!(r#"{{"pairs": [{{"graph_1": {{{graph_1}}}, "graph_2": {{{good}}}}}]}}"#)
}
