//! The command line as a user runs it: `--help` everywhere, and `graphs` / `pairs` on a small
//! dataset written here (resumable, outputs readable by the libraries).

use crate::common::{write_dataset, xtask};
use std::path::Path;
use std::process::Command;

#[test]
fn every_command_has_help() {
    let top = String::from_utf8(xtask(&["--help"]).stdout).unwrap();
    for command in [
        "graphs",
        "pairs",
        "simulate",
        "kitti360",
        "render",
        "score",
        "reproduce",
        "odometry",
        "slam",
        "evaluate",
        "train",
        "bench",
    ] {
        assert!(top.contains(command), "`{command}` missing from:\n{top}");
        let help = String::from_utf8(xtask(&[command, "--help"]).stdout).unwrap();
        assert!(help.contains("Usage"), "{command}: {help}");
    }
    // Every command that encodes, scores or trains takes the device.
    for command in ["score", "train", "evaluate", "slam", "bench", "reproduce"] {
        let help = String::from_utf8(xtask(&[command, "--help"]).stdout).unwrap();
        assert!(help.contains("--device <DEVICE>"), "{command}: {help}");
    }
    let help = String::from_utf8(xtask(&["evaluate", "--help"]).stdout).unwrap();
    for flag in [
        "--graphs",
        "--pairs",
        "--checkpoint",
        "--out",
        "--model",
        "--method",
        "--dataset",
        "--sequence",
    ] {
        assert!(help.contains(flag), "`{flag}` missing from:\n{help}");
    }
}

/// `graphs --dataset DATASET --sequence 00 --out OUT`.
fn graphs_args<'a>(dataset: &'a Path, out: &'a Path) -> [&'a str; 7] {
    let path = |p: &'a Path| p.to_str().expect("temp paths are UTF-8");
    [
        "graphs",
        "--dataset",
        path(dataset),
        "--sequence",
        "00",
        "--out",
        path(out),
    ]
}

#[test]
fn graphs_and_pairs_run_and_resume() {
    let dir = tempfile::tempdir().unwrap();
    let (dataset, graphs) = (dir.path().join("data"), dir.path().join("graphs"));
    write_dataset(&dataset, "00", 3);
    let args = graphs_args(&dataset, &graphs);
    let first = String::from_utf8(xtask(&args).stdout).unwrap();
    assert!(
        first.contains("3 graphs written, 0 already present"),
        "{first}"
    );
    let graph = semgraph::graph_file::read_graph(&graphs.join("00/000001.json")).unwrap();
    let classes: Vec<u8> = graph.nodes.iter().map(|n| n.class).collect();
    assert_eq!(classes, vec![0, 5]); // the car, then the building
    assert!(graph.pose.is_some());
    let again = String::from_utf8(xtask(&args).stdout).unwrap();
    assert!(
        again.contains("0 graphs written, 3 already present"),
        "{again}"
    );

    let pairs = dir.path().join("pairs.txt");
    let out = xtask(&[
        "pairs",
        "--dataset",
        dataset.to_str().unwrap(),
        "--sequence",
        "00",
        "--out",
        pairs.to_str().unwrap(),
    ]);
    let text = String::from_utf8(out.stdout).unwrap();
    // Frames 10 m apart: the three self pairs are revisits, nothing else is within 3 m.
    assert!(text.contains("3 positives"), "{text}");
    let counts: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("pairs.txt.counts.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(counts["positives"], 3);
}

#[test]
fn bad_input_fails_with_the_file_named() {
    let dir = tempfile::tempdir().unwrap();
    let dataset = dir.path().join("data");
    write_dataset(&dataset, "00", 1);
    let bin = semgraph::dataset::SequenceDir::new(&dataset, "00").velodyne(0);
    std::fs::write(&bin, [0u8; 21]).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(graphs_args(&dataset, &dir.path().join("g")))
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("000000.bin") && err.contains("not a multiple of 16"),
        "{err}"
    );
}

#[test]
fn reproduce_with_no_epochs_exits_non_zero_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("out");
    let out_arg = out_dir.display().to_string();
    let out = Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(["reproduce", "--quick", "--epochs", "0", "--out", &out_arg])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("epochs"), "{err}");
    assert!(!out_dir.exists());
}

#[test]
fn a_device_the_build_lacks_is_refused_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("out");
    let out_arg = out_dir.display().to_string();
    let run = |device: &str| {
        Command::new(env!("CARGO_BIN_EXE_xtask"))
            .args([
                "reproduce",
                "--quick",
                "--device",
                device,
                "--out",
                &out_arg,
            ])
            .output()
            .unwrap()
    };
    let unknown = run("tpu");
    assert!(!unknown.status.success());
    let err = String::from_utf8_lossy(&unknown.stderr);
    assert!(err.contains("`tpu` is not a device"), "{err}");
    if !cfg!(feature = "wgpu") {
        let out = run("wgpu");
        assert_eq!(out.status.code(), Some(1));
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains("--device wgpu") && err.contains("`wgpu` feature"),
            "{err}"
        );
    }
    assert!(!out_dir.exists());
}

#[test]
fn bench_quick_writes_every_figure() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("bench.json");
    let printed = xtask(&["bench", "--quick", "--out", out.to_str().unwrap()]);
    let table = String::from_utf8(printed.stdout).unwrap();
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    for key in [
        "train_pairs_per_s",
        "encode_graphs_per_s",
        "compare_per_s",
        "graph_build_ms",
        "sim_scans_per_s",
        "train_peak_rss_bytes",
        "retrieval_query_ms",
    ] {
        let value = json[key].as_f64().unwrap_or(f64::NAN);
        assert!(value.is_finite() && value > 0.0, "{key} = {value}");
    }
    assert!(json["threads"].as_u64().unwrap() >= 1);
    assert!(!json["cpu_model"].as_str().unwrap().is_empty());
    assert_eq!(json["quick"], serde_json::Value::Bool(true));
    // The one-core rows ran on one thread; the table shows each row's threads and target.
    let rows = json["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 7);
    for row in rows {
        let one_core = !matches!(
            row["key"].as_str(),
            Some("train_pairs_per_s" | "train_peak_rss_bytes")
        );
        if one_core {
            assert_eq!(row["threads"], 1, "{row}");
        }
        assert!(table.contains(row["figure"].as_str().unwrap()), "{table}");
    }
}
