//! The command line as a user runs it: `--help` everywhere, and `graphs` / `pairs` on a small
//! dataset written here (resumable, outputs readable by the libraries).

use semgraph::calib::write_calib;
use semgraph::labels::write_labels;
use semgraph::math::Iso3;
use semgraph::poses::write_poses;
use semgraph::{Label, Scan};
use std::path::Path;
use std::process::{Command, Output};

fn xtask(args: &[&str]) -> Output {
    let out = Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(args)
        .output()
        .expect("run xtask");
    assert!(
        out.status.success(),
        "xtask {args:?} failed:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

#[test]
fn every_command_has_help() {
    let top = String::from_utf8(xtask(&["--help"]).stdout).unwrap();
    for command in [
        "graphs",
        "pairs",
        "simulate",
        "render",
        "score",
        "reproduce",
        "odometry",
        "slam",
    ] {
        assert!(top.contains(command), "`{command}` missing from:\n{top}");
        let help = String::from_utf8(xtask(&[command, "--help"]).stdout).unwrap();
        assert!(help.contains("Usage"), "{command}: {help}");
    }
}

/// A sequence of `frames` scans of one car instance and a wall, 10 m apart along z.
fn write_dataset(root: &Path, frames: usize) {
    let seq = semgraph::dataset::SequenceDir::new(root, "00");
    for f in 0..frames {
        let mut xyz: Vec<[f32; 3]> = (0..200)
            .map(|i| {
                [
                    5.0 + (i % 20) as f32 * 0.1,
                    2.0 + (i / 20) as f32 * 0.1,
                    -1.0,
                ]
            })
            .collect();
        let mut labels = vec![Label::new(10, 1); xyz.len()];
        xyz.extend((0..400).map(|i| {
            [
                -10.0 + (i % 40) as f32 * 0.5,
                12.0,
                -1.5 + (i / 40) as f32 * 0.5,
            ]
        }));
        labels.resize(xyz.len(), Label::new(50, 0));
        Scan {
            remission: vec![0.2; xyz.len()],
            xyz,
        }
        .write(&seq.velodyne(f))
        .unwrap();
        write_labels(&seq.labels(f), &labels).unwrap();
    }
    let poses: Vec<Iso3> = (0..frames)
        .map(|f| Iso3::translation(0.0, 0.0, f as f64 * 10.0))
        .collect();
    write_poses(&seq.poses(), &poses).unwrap();
    write_calib(&seq.calib(), &Iso3::identity()).unwrap();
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
    write_dataset(&dataset, 3);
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
    write_dataset(&dataset, 1);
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
