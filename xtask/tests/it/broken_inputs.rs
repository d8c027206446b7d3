//! Every subcommand on broken input (the table of FUZZING.md): each fails with a non-zero exit
//! (never a panic), names the file or flag, states the problem, and leaves no half-written
//! file in its output (no `.tmp`, every file it did write complete and readable).

use crate::common::{Scratch, files_under, xtask_fails};
use std::path::{Path, PathBuf};

use crate::common::path_str as s;

/// Runs `args`, expecting a failure whose stderr holds every one of `expected`, and checks
/// `out`: nothing there, or only complete files that `complete` accepts.
fn fails(args: &[String], expected: &[&str], out: &Path, complete: impl Fn(&Path) -> bool) {
    let (_, err) = xtask_fails(args);
    for e in expected {
        assert!(err.contains(e), "{args:?}: `{e}` not in:\n{err}");
    }
    for file in files_under(out) {
        let name = file.file_name().unwrap().to_string_lossy().into_owned();
        assert!(!name.ends_with(".tmp"), "{args:?} left {}", file.display());
        assert!(
            name == semgraph::LOCK_FILE || complete(&file),
            "{args:?} left an incomplete {}",
            file.display()
        );
    }
    if out.extension().is_some() {
        assert!(!out.exists(), "{args:?} wrote {}", out.display());
    }
}

/// Nothing is acceptable in the output.
fn nothing(_: &Path) -> bool {
    false
}

fn args(words: &[&str]) -> Vec<String> {
    words.iter().map(|w| w.to_string()).collect()
}

#[test]
fn graphs_on_broken_scans_labels_poses_and_class_maps() {
    let sc = Scratch::new();
    let seq = sc.sequence();
    // Each case writes into its own folder: frames done by an earlier case would be skipped.
    let run = |out: &str, extra: &[&str]| {
        let mut a = args(&[
            "graphs",
            "--dataset",
            &s(&sc.path("data")),
            "--sequence",
            "00",
        ]);
        a.extend(args(&["--out", &s(&sc.path(out)), "--jobs", "1"]));
        a.extend(args(extra));
        (a, sc.path(out))
    };
    // Complete files: the graphs of the good frames and the folder's settings record.
    let graph_ok = |p: &Path| {
        if p.ends_with(semgraph::batch::GRAPH_SETTINGS_FILE) {
            let text = std::fs::read_to_string(p).unwrap();
            serde_json::from_str::<serde_json::Value>(&text).is_ok()
        } else {
            semgraph::graph_file::read_graph(p).is_ok()
        }
    };
    let check =
        |(a, out): (Vec<String>, PathBuf), expected: &[&str], complete: &dyn Fn(&Path) -> bool| {
            fails(&a, expected, &out, complete)
        };

    let bin = std::fs::read(seq.velodyne(1)).unwrap();
    std::fs::write(seq.velodyne(1), &bin[..bin.len() - 3]).unwrap();
    check(
        run("g1", &[]),
        &["000001.bin", "not a multiple of 16"],
        &graph_ok,
    );
    std::fs::write(seq.velodyne(1), &bin).unwrap();

    let label = std::fs::read(seq.labels(2)).unwrap();
    std::fs::write(seq.labels(2), &label[..label.len() - 4]).unwrap();
    check(
        run("g2", &[]),
        &["000002.label", "599 labels for 600 points"],
        &graph_ok,
    );
    std::fs::write(seq.labels(2), [label.clone(), label.clone()].concat()).unwrap();
    check(
        run("g3", &[]),
        &["000002.label", "1200 labels for 600 points"],
        &graph_ok,
    );
    std::fs::write(seq.labels(2), &label).unwrap();

    let poses = std::fs::read_to_string(seq.poses()).unwrap();
    let mut lines: Vec<&str> = poses.lines().collect();
    lines[1] = "1 0 0 0 0 1 0 0 0 0 1 zero";
    std::fs::write(seq.poses(), lines.join("\n")).unwrap();
    check(
        run("g4", &[]),
        &["poses.txt:2", "`zero` is not a finite number"],
        &nothing,
    );
    std::fs::write(seq.poses(), poses.lines().next().unwrap()).unwrap();
    check(
        run("g5", &[]),
        &["poses.txt", "1 poses for frames up to 2"],
        &nothing,
    );
    std::fs::write(seq.poses(), &poses).unwrap();

    let map = sc.file("map.json", "{\"name\": \"broken\", \"learning_classes\": [");
    check(
        run("g6", &["--class-map", &map]),
        &["map.json", "EOF"],
        &nothing,
    );

    let (mut a, out) = run("g7", &[]);
    a[2] = s(&sc.path("nowhere"));
    fails(&a, &["nowhere", "sequences/00"], &out, nothing);
}

#[test]
fn pairs_on_broken_lists_and_poses() {
    let sc = Scratch::new();
    let out = sc.path("pairs.txt");
    let run = |list: &str| {
        args(&[
            "pairs",
            "--dataset",
            &s(&sc.path("data")),
            "--sequence",
            "00",
            "--list",
            list,
            "--out",
            &s(&out),
        ])
    };
    let list = sc.file("list.txt", "0 1\n1 two\n");
    fails(
        &run(&list),
        &["list.txt:2", "expected two frame numbers"],
        &out,
        nothing,
    );
    let list = sc.file("list.txt", "0 1\n0 7\n");
    fails(
        &run(&list),
        &["list.txt", "(0, 7)", "3 poses"],
        &out,
        nothing,
    );
    let list = sc.file("list.txt", [0xffu8, 0xfe, b'\n']);
    fails(&run(&list), &["list.txt", "UTF-8"], &out, nothing);
    std::fs::remove_file(sc.sequence().poses()).unwrap();
    let list = sc.file("list.txt", "0 1\n");
    fails(&run(&list), &["poses.txt", "No such file"], &out, nothing);
}

#[test]
fn simulate_on_broken_sensors_phenomena_and_trajectories() {
    let sc = Scratch::new();
    let out = sc.path("sim");
    let kitti = sc.path("kitti");
    let run = |extra: &[&str]| {
        let mut a = args(&["simulate", "--sequence", "00", "--out", &s(&out)]);
        a.extend(args(&["--kitti", &s(&kitti), "--frames", "0..1"]));
        a.extend(args(extra));
        a
    };
    let lidar = sc.file("lidar.json", "{\"beams\": 64,");
    fails(&run(&["--lidar", &lidar]), &["lidar.json"], &out, nothing);
    fails(
        &run(&["--phenomena", "rain"]),
        &["--phenomena", "rain"],
        &out,
        nothing,
    );
    sc.file("kitti/poses/00.txt", "1 0 0 0 0 1 0 0 0 0 1\n");
    sc.file("kitti/calib/00.txt", "Tr: 1 0 0 0 0 1 0 0 0 0 1 0\n");
    let err = &["00.txt:1", "12"];
    fails(&run(&["--trajectory", "kitti"]), err, &out, nothing);
    sc.file("kitti/poses/00.txt", "1 0 0 0 0 1 0 0 0 0 1 0\n");
    sc.file("kitti/calib/00.txt", "P0: 1 2 3\n");
    fails(
        &run(&["--trajectory", "kitti"]),
        &["calib/00.txt"],
        &out,
        nothing,
    );
}

#[test]
fn render_score_and_evaluate_on_broken_scans_checkpoints_and_pairs() {
    let sc = Scratch::new();
    let png = sc.path("frame.png");
    let render = |frame: &str| {
        let mut a = args(&[
            "render",
            "--dataset",
            &s(&sc.path("data")),
            "--sequence",
            "00",
        ]);
        a.extend(args(&["--frame", frame, "--out", &s(&png)]));
        a
    };
    fails(&render("7"), &["000007.bin", "No such file"], &png, nothing);
    std::fs::write(sc.sequence().velodyne(0), [1u8; 17]).unwrap();
    fails(
        &render("0"),
        &["000000.bin", "not a multiple of 16"],
        &png,
        nothing,
    );

    let pth = sc.file("model.pth", b"PK\x03\x04 not really a zip");
    let pairs = sc.file("pairs.json", "{\"pairs\": [{\"graph_1\": {}}]}");
    let scores = sc.path("scores.json");
    let score = |checkpoint: &str, pairs: &str| {
        let mut a = args(&["score", "--model", "sgpr", "--checkpoint", checkpoint]);
        a.extend(args(&["--pairs", pairs, "--out", &s(&scores)]));
        a
    };
    fails(&score(&pth, &pairs), &["model.pth"], &scores, nothing);
    if let Some(shared_sgpr) =
        semgraph::shared::shared_path_for_test("reference/checkpoints/sgpr_model.pth")
    {
        fails(
            &score(&s(&shared_sgpr), &pairs),
            &["pairs.json", "missing field"],
            &scores,
            nothing,
        );
    }
    let stem = s(&sc.path("own/model"));
    sc.file("own/model.json", "{\"encoder\": 3}");
    fails(&score(&stem, &pairs), &["own/model.json"], &scores, nothing);

    let eval_out = sc.path("eval");
    let evaluate = |method: &str, list: &str, extra: &[&str]| {
        let mut a = args(&["evaluate", "--method", method, "--pairs", list]);
        a.extend(args(&[
            "--out",
            &s(&eval_out),
            "--dataset",
            &s(&sc.path("data")),
        ]));
        a.extend(args(&["--sequence", "00"]));
        a.extend(args(extra));
        a
    };
    let list = sc.file("list.txt", "0 1\n1 x\n");
    fails(
        &evaluate("sc", &list, &[]),
        &["list.txt:2"],
        &eval_out,
        nothing,
    );
    let list = sc.file("list.txt", "0 1\n");
    let extra = [
        "--checkpoint",
        pth.as_str(),
        "--graphs",
        "nowhere",
        "--model",
        "sgpr",
    ];
    fails(
        &evaluate("network", &list, &extra),
        &["model.pth"],
        &eval_out,
        nothing,
    );
}

#[test]
fn train_and_reproduce_on_broken_models_and_folders() {
    let sc = Scratch::new();
    let out = sc.path("run");
    let model = sc.file("model.json", "{\"encoder\": {\"conv\": \"Gat\"}");
    let train = args(&[
        "train",
        "--dataset",
        &s(&sc.path("data")),
        "--graphs",
        &s(&sc.path("graphs")),
        "--model",
        &model,
        "--out",
        &s(&out),
        "--train-sequences",
        "00",
        "--validation-sequence",
        "00",
    ]);
    fails(&train, &["model.json"], &out, nothing);

    let blocker = sc.file("blocker", "a file where a folder should be");
    let reproduce = args(&["reproduce", "--quick", "--out", &format!("{blocker}/work")]);
    fails(&reproduce, &["blocker"], &sc.path("blocker/work"), nothing);
}

#[test]
fn odometry_and_slam_on_broken_scans_sensors_and_checkpoints() {
    let sc = Scratch::new();
    let out = sc.path("trajectory");
    let run = |command: &str, extra: &[&str]| {
        let target = if command == "odometry" {
            out.join("poses.txt")
        } else {
            out.clone()
        };
        let mut a = args(&[
            command,
            "--dataset",
            &s(&sc.path("data")),
            "--sequence",
            "00",
        ]);
        a.extend(args(&["--out", &s(&target), "--lidar", "vlp16"]));
        a.extend(args(extra));
        a
    };
    let lidar = sc.file("lidar.json", "{\"beams\": 64,");
    let odometry = run("odometry", &[]);
    let mut bad_lidar = odometry.clone();
    let at = bad_lidar.iter().position(|a| a == "vlp16").unwrap();
    bad_lidar[at] = lidar;
    fails(&bad_lidar, &["lidar.json"], &out, nothing);

    let seq = sc.sequence();
    let bin = std::fs::read(seq.velodyne(1)).unwrap();
    std::fs::write(seq.velodyne(1), &bin[..bin.len() - 3]).unwrap();
    fails(
        &odometry,
        &["000001.bin", "not a multiple of 16"],
        &out,
        nothing,
    );
    std::fs::write(seq.velodyne(1), &bin).unwrap();

    let pth = sc.file("model.pth", b"PK\x03\x04 not really a zip");
    fails(
        &run("slam", &["--checkpoint", &pth]),
        &["model.pth"],
        &out,
        nothing,
    );
}
