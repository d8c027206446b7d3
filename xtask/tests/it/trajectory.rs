//! `odometry` and `slam` on a short simulated sequence, and their errors on bad input.

use crate::common::xtask;
use std::path::Path;
use std::process::Command;

fn ok(args: &[&str]) -> String {
    String::from_utf8_lossy(&xtask(args).stdout).into_owned()
}

fn failure(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(args)
        .output()
        .expect("run xtask");
    assert!(!out.status.success(), "xtask {args:?} should fail");
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Six VLP-16 scans of the generated loop 00.
fn simulate(root: &Path) {
    let out = root.to_str().unwrap();
    ok(&[
        "simulate",
        "--sequence",
        "00",
        "--out",
        out,
        "--frames",
        "0..6",
        "--lidar",
        "vlp16",
        "--trajectory",
        "generated",
        "--jobs",
        "1",
    ]);
}

fn odometry_args<'a>(dataset: &'a str, out: &'a str) -> Vec<&'a str> {
    vec![
        "odometry",
        "--dataset",
        dataset,
        "--sequence",
        "00",
        "--out",
        out,
        "--lidar",
        "vlp16",
    ]
}

#[test]
fn odometry_writes_poses_and_metrics_and_fails_on_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    simulate(&data);
    let data_s = data.to_str().unwrap();
    for semantics in [true, false] {
        let out = dir.path().join(format!("odometry-{semantics}.txt"));
        let mut args = odometry_args(data_s, out.to_str().unwrap());
        if !semantics {
            args.push("--no-semantics");
        }
        let text = ok(&args);
        assert!(text.contains("ATE"), "{text}");
        let poses = semgraph::poses::read_poses(&out).unwrap();
        assert_eq!(poses.len(), 6);
        let metrics: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(format!("{}.json", out.display())).unwrap(),
        )
        .unwrap();
        let ate = metrics["ate"]["rmse"].as_f64().unwrap();
        assert!(ate < 0.5, "ATE {ate} m over six frames");
    }

    let seq = semgraph::dataset::SequenceDir::new(&data, "00");
    let out = dir.path().join("o.txt");
    let out_s = out.to_str().unwrap();
    // Malformed ground truth: the error names poses.txt and the line.
    let poses = std::fs::read_to_string(seq.poses()).unwrap();
    std::fs::write(seq.poses(), "1 2 3\n").unwrap();
    let err = failure(&odometry_args(data_s, out_s));
    assert!(err.contains("poses.txt:1"), "{err}");
    // No ground truth: still runs, without an ATE.
    std::fs::remove_file(seq.poses()).unwrap();
    let text = ok(&odometry_args(data_s, out_s));
    assert!(text.contains("ATE n/a"), "{text}");
    std::fs::write(seq.poses(), poses).unwrap();
    // A missing label file is named.
    std::fs::remove_file(seq.labels(3)).unwrap();
    let err = failure(&odometry_args(data_s, out_s));
    assert!(err.contains("000003.label"), "{err}");
    // No scans at all.
    let err = failure(&odometry_args(
        dir.path().join("nothing").to_str().unwrap(),
        out_s,
    ));
    assert!(err.contains("velodyne"), "{err}");
}

fn slam_args<'a>(data: &'a Path, out: &'a Path, checkpoint: &'a Path) -> Vec<&'a str> {
    let path = |p: &'a Path| p.to_str().unwrap();
    vec![
        "slam",
        "--dataset",
        path(data),
        "--sequence",
        "00",
        "--out",
        path(out),
        "--lidar",
        "vlp16",
        "--checkpoint",
        path(checkpoint),
    ]
}

#[test]
fn slam_writes_every_output_and_a_g2o_graph_that_reads_back() {
    let Some(checkpoint) =
        semgraph::shared::shared_path_for_test("reference/checkpoints/slc_fusion_best.pth")
    else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    simulate(&data);
    let out = dir.path().join("slam");
    let text = ok(&slam_args(&data, &out, &checkpoint));
    assert!(text.contains("ATE odometry"), "{text}");
    for file in ["odometry.txt", "optimized.txt"] {
        assert_eq!(
            semgraph::poses::read_poses(&out.join(file)).unwrap().len(),
            6,
            "{file}"
        );
    }
    let graph = semreg::g2o::read_g2o(&out.join("graph.g2o")).unwrap();
    assert_eq!((graph.poses.len(), graph.edges.len()), (6, 5));
    let loops: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("loops.json")).unwrap()).unwrap();
    assert!(
        loops["loops"].as_array().unwrap().is_empty(),
        "six frames cannot close a loop"
    );
    let metrics: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    assert!(metrics["ate_odometry"]["rmse"].as_f64().is_some());
    // A checkpoint that is not one is named.
    let bad = dir.path().join("bad.pth");
    std::fs::write(&bad, b"not a checkpoint").unwrap();
    let err = failure(&slam_args(&data, &out, &bad));
    assert!(err.contains("bad.pth"), "{err}");
}
