//! Defect 6: a pose whose rotation block is not a rotation was accepted and changed
//! (`from_matrix_unchecked`): a zero block became diag(-0.25, -0.25, 0.25), 5 x R became
//! 4 x R. Now `semgraph::poses::pose_from_row`, the one reader of a pose row (`poses.txt`,
//! `calib.txt`, a graph's `pose`), refuses a block whose `R^T R` is off the identity by
//! more than 1e-4, or a reflection, naming the file and line.

use super::{Scratch, args, refused};

#[test]
fn graphs_refuses_a_pose_that_is_not_a_rotation_naming_the_line() {
    let sc = Scratch::new();
    let poses = std::fs::read_to_string(sc.sequence().poses()).unwrap();
    for (bad, out) in [
        ("0 0 0 0 0 0 0 0 0 0 0 10", "g1"),
        ("5 0 0 0 0 5 0 0 0 0 5 10", "g2"),
        ("-1 0 0 0 0 1 0 0 0 0 1 10", "g3"),
    ] {
        let mut lines: Vec<&str> = poses.lines().collect();
        lines[1] = bad;
        std::fs::write(sc.sequence().poses(), lines.join("\n")).unwrap();
        let mut a = args(&["graphs", "--dataset", &sc.at("data"), "--sequence", "00"]);
        a.extend(args(&["--out", &sc.at(out)]));
        refused(&a, &["poses.txt:2", "not a rotation"], &sc.path(out));
    }
}

#[test]
fn a_calibration_that_is_not_a_rotation_is_refused_naming_the_file() {
    let sc = Scratch::new();
    sc.file(
        "data/sequences/00/calib.txt",
        "Tr: 5 0 0 0 0 5 0 0 0 0 5 0\n",
    );
    let out = sc.path("odo/poses.txt");
    let mut a = args(&["odometry", "--dataset", &sc.at("data"), "--sequence", "00"]);
    a.extend(args(&["--lidar", "vlp16", "--out", &super::s(&out)]));
    refused(&a, &["calib.txt:1", "not a rotation"], &out);
}

#[test]
fn a_graph_pose_that_is_not_a_rotation_is_refused_naming_the_file() {
    let text = r#"{"nodes": [0], "centers": [[1, 2, 3]], "pose": [0,0,0,1, 0,0,0,2, 0,0,0,3]}"#;
    let err = semgraph::graph_file::graph_from_json_str("g/000004.json".as_ref(), text)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("g/000004.json") && err.contains("not a rotation"),
        "{err}"
    );
}
