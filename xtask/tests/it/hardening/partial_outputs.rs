//! Defect 5: a command that failed left part of its output: `odometry --frames 1..2` wrote
//! its pose file before failing on the ATE ("1 poses are too few to align", naming
//! nothing); `slam` left `odometry.txt`, `optimized.txt`, `graph.g2o` and `loops.json`
//! without `metrics.json` (beside an old run's `metrics.json`); `evaluate` left `scores.csv`
//! when `metrics.json` could not be written. Now a command's files are written into a
//! temporary folder and moved into place together ([`semgraph::write_folder_atomic`]), and
//! a run of fewer than two frames is refused up front, naming `--frames`.

use super::{Scratch, args, refused};
use crate::common::{files_under, xtask_fails};

#[test]
fn odometry_of_one_frame_is_refused_before_anything_is_written() {
    let sc = Scratch::new();
    let out = sc.path("odo/poses.txt");
    let mut a = args(&["odometry", "--dataset", &sc.at("data"), "--sequence", "00"]);
    a.extend(args(&[
        "--frames",
        "1..2",
        "--lidar",
        "vlp16",
        "--out",
        &super::s(&out),
    ]));
    refused(&a, &["--frames 1..2", "at least 2"], &out);
    assert!(!sc.path("odo/poses.txt.json").exists());
}

#[test]
fn a_failed_slam_run_leaves_an_old_runs_folder_as_it_was() {
    let sc = Scratch::new();
    let out = sc.path("run");
    let old = [
        "odometry.txt",
        "optimized.txt",
        "graph.g2o",
        "loops.json",
        "metrics.json",
    ];
    for name in old {
        sc.file(&format!("run/{name}"), format!("old {name}"));
    }
    let mut a = args(&["slam", "--dataset", &sc.at("data"), "--sequence", "00"]);
    a.extend(args(&[
        "--frames", "1..2", "--lidar", "vlp16", "--scorer", "sc",
    ]));
    a.extend(args(&["--out", &super::s(&out)]));
    let (_, err) = xtask_fails(&a);
    assert!(err.contains("--frames 1..2"), "{err}");
    assert_eq!(files_under(&out).len(), old.len());
    for name in old {
        let text = std::fs::read_to_string(out.join(name)).unwrap();
        assert_eq!(text, format!("old {name}"), "{name} was replaced");
    }
}

#[test]
fn evaluate_writes_no_scores_when_its_metrics_cannot_be_written() {
    let sc = Scratch::new();
    let out = sc.path("eval");
    // A folder where metrics.json goes: the scores are ready, the metrics cannot be moved in.
    std::fs::create_dir_all(out.join("metrics.json")).unwrap();
    let list = sc.file("list.txt", "0 0\n1 1\n0 2\n");
    let mut a = args(&["evaluate", "--method", "sc", "--pairs", &list]);
    a.extend(args(&["--dataset", &sc.at("data"), "--sequence", "00"]));
    a.extend(args(&["--out", &super::s(&out)]));
    refused(&a, &["metrics.json", "a folder"], &out);
    assert!(!out.join("scores.csv").exists());
}
