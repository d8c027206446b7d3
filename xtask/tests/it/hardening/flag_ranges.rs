//! Defect 10: flag values were accepted unchecked, exit 0: `render --size 0` (a 1 x 1 image
//! said to be "0 px"), `--extent 0`, `NaN` or `-50`; `pairs --negatives-per-positive NaN`
//! or `-5` (no negatives); `simulate --stride 0` (run as 1); `slam --keyframe-every 0`,
//! `--score-threshold NaN` or `2` (nothing passes; the threshold was not in `metrics.json`);
//! frame ranges past the data, silently clipped; `reproduce --stride 0`, `--node-counts 0`,
//! `--pairs-per-sequence 0`, `--trajectory-frames 0`. Now each is refused at parse time by
//! the flag's value parser (`xtask/src/flag_values.rs`), naming the flag, exit code 2; a
//! range past the data is refused naming `--frames` and where the data ends.

use super::{Scratch, args, flag_refused, refused};
use crate::common::xtask;

#[test]
fn render_pairs_simulate_and_slam_refuse_values_out_of_range() {
    let sc = Scratch::new();
    let data = sc.at("data");
    let png = sc.path("frame.png");
    let render = |flag: &str| {
        let mut a = args(&[
            "render",
            "--dataset",
            &data,
            "--sequence",
            "00",
            "--frame",
            "0",
        ]);
        a.extend(args(&["--out", &super::s(&png), flag]));
        a
    };
    for flag in [
        "--size=0",
        "--size=20000",
        "--extent=0",
        "--extent=NaN",
        "--extent=-50",
    ] {
        let name = flag.split('=').next().unwrap();
        flag_refused(&render(flag), name, &png);
    }
    let list = sc.path("pairs.txt");
    for value in ["NaN", "-5", "0"] {
        let mut a = args(&["pairs", "--dataset", &data, "--sequence", "00"]);
        a.extend(args(&["--out", &super::s(&list)]));
        a.push(format!("--negatives-per-positive={value}"));
        flag_refused(&a, "--negatives-per-positive", &list);
    }
    let sim = sc.path("sim");
    let mut a = args(&["simulate", "--sequence", "00", "--trajectory", "generated"]);
    a.extend(args(&[
        "--frames",
        "0..1",
        "--stride",
        "0",
        "--out",
        &super::s(&sim),
    ]));
    flag_refused(&a, "--stride", &sim);
    let run = sc.path("slam");
    for flag in [
        "--keyframe-every=0",
        "--score-threshold=NaN",
        "--score-threshold=2",
    ] {
        let mut a = args(&[
            "slam",
            "--dataset",
            &data,
            "--sequence",
            "00",
            "--scorer",
            "sc",
        ]);
        a.extend(args(&["--lidar", "vlp16", "--out", &super::s(&run), flag]));
        flag_refused(&a, flag.split('=').next().unwrap(), &run);
    }
}

#[test]
fn frame_ranges_past_the_data_are_refused_not_clipped() {
    let sc = Scratch::new();
    let out = sc.path("odo/poses.txt");
    let mut a = args(&["odometry", "--dataset", &sc.at("data"), "--sequence", "00"]);
    a.extend(args(&[
        "--frames",
        "0..50",
        "--lidar",
        "vlp16",
        "--out",
        &super::s(&out),
    ]));
    refused(&a, &["--frames 0..50", "0..3 only"], &out);
    let sim = sc.path("sim");
    let mut a = args(&["simulate", "--sequence", "00", "--trajectory", "generated"]);
    a.extend(args(&["--frames", "0..10000000", "--out", &super::s(&sim)]));
    refused(&a, &["--frames 0..10000000", "only"], &sim);
}

#[test]
fn reproduce_refuses_its_counts_up_front() {
    let sc = Scratch::new();
    let out = sc.path("work");
    for (flag, value) in [
        ("--stride", "0"),
        ("--node-counts", "0"),
        ("--node-counts", "30,0"),
        ("--pairs-per-sequence", "0"),
        ("--trajectory-frames", "0"),
        ("--trajectory-frames", "1"),
        ("--epochs", "0"),
    ] {
        let a = args(&[
            "reproduce",
            "--quick",
            "--out",
            &super::s(&out),
            flag,
            value,
        ]);
        flag_refused(&a, flag, &out);
    }
}

#[test]
fn slam_records_its_score_threshold() {
    let sc = Scratch::new();
    let data = sc.path("sim");
    let mut a = vec!["simulate", "--sequence", "00", "--trajectory", "generated"];
    a.extend([
        "--frames", "0..3", "--lidar", "vlp16", "--jobs", "1", "--out",
    ]);
    xtask(&[a, vec![data.to_str().unwrap()]].concat());
    let run = sc.path("slam");
    let mut a = vec![
        "slam",
        "--dataset",
        data.to_str().unwrap(),
        "--sequence",
        "00",
    ];
    a.extend([
        "--scorer",
        "sc",
        "--lidar",
        "vlp16",
        "--score-threshold",
        "0.75",
    ]);
    xtask(&[a, vec!["--out", run.to_str().unwrap()]].concat());
    let metrics: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(metrics["score_threshold"].as_f64(), Some(0.75));
}
