//! Real SemanticKITTI scans through every command: frames 0-3 of sequence 00 with their
//! ground-truth labels, poses and calibration (`../shared/kitti/real`; each test skips with a
//! message without it, and fails under CI). `graphs` builds their semantic graphs, `pairs`
//! labels them from the poses (all revisits, so `evaluate` refuses them, naming why), `score`
//! scores them and a far place with both released checkpoints, `odometry` drives the four frames with and without semantics, `render`
//! draws one; a damaged copy is refused with the errors simulated input gets.

use crate::common::{Scratch, files_under, graphs_args, path_str, xtask, xtask_fails};
use std::path::{Path, PathBuf};

/// The real dataset root (holding `sequences/00`), or `None` with a message.
fn real_dataset() -> Option<PathBuf> {
    semgraph::shared::shared_path_for_test("kitti/real/sequences/00")
        .map(|sequence| sequence.parent().unwrap().parent().unwrap().to_path_buf())
}

/// The released checkpoint `name`, or `None` with a message.
fn released(name: &str) -> Option<PathBuf> {
    semgraph::shared::shared_path_for_test(&format!("reference/checkpoints/{name}"))
}

/// `xtask graphs` of the real sequence into `out`; returns the sequence's graph folder.
fn real_graphs(dataset: &Path, out: &Path) -> PathBuf {
    let args = graphs_args(&path_str(dataset), &path_str(out));
    xtask(&args.iter().map(String::as_str).collect::<Vec<_>>());
    out.join("00")
}

/// The real dataset and a scratch folder, or `None` (with a message) without the dataset.
fn real_and_scratch() -> Option<(PathBuf, Scratch)> {
    real_dataset().map(|dataset| (dataset, Scratch::new()))
}

#[test]
fn real_scans_give_graphs_pairs_and_released_model_scores() {
    let (Some(dataset), Some(slc), Some(sgpr)) = (
        real_dataset(),
        released("slc_fusion_best.pth"),
        released("sgpr_model.pth"),
    ) else {
        return;
    };
    let sc = Scratch::new();
    let graphs = real_graphs(&dataset, &sc.path("graphs"));
    let frame_0 = semgraph::graph_file::read_graph(&graphs.join("000000.json")).unwrap();
    // SG_PR's released builder gives frame 0 39 nodes (its per-class counts are checked in
    // semgraph's tests); every node inside the 50 m of a SemanticKITTI scan's objects.
    assert_eq!(frame_0.nodes.len(), 39);
    assert!(
        frame_0
            .nodes
            .iter()
            .all(|n| n.centroid.x.hypot(n.centroid.y) < 80.0)
    );
    // The four frames are 0.86 m apart: every pair is a revisit by the poses.
    let pairs = sc.at("pairs.txt");
    let dataset_str = path_str(&dataset);
    xtask(&[
        "pairs",
        "--dataset",
        &dataset_str,
        "--sequence",
        "00",
        "--out",
        &pairs,
        "--seed",
        "1",
    ]);
    let list = std::fs::read_to_string(&pairs).unwrap();
    let labelled: Vec<&str> = list.lines().filter(|l| !l.starts_with('#')).collect();
    assert_eq!(labelled.len(), 10, "{list}");
    assert!(
        labelled
            .iter()
            .all(|l| l.split_whitespace().nth(2) == Some("1"))
    );
    // With no non-revisit among them, `evaluate` has no max F1 to give, and says so.
    let (Some(other), graphs_str) = (
        semgraph::shared::shared_path_for_test("reference/graphs/00_000250.json"),
        path_str(&graphs),
    ) else {
        return;
    };
    let out = sc.at("eval");
    let (_, err) = xtask_fails(&[
        "evaluate",
        "--graphs",
        &graphs_str,
        "--pairs",
        &pairs,
        "--checkpoint",
        &path_str(&slc),
        "--out",
        &out,
    ]);
    assert!(err.contains("10 revisits and 0 non-revisits"), "{err}");
    // So `score` takes the six revisits, and frame 250 of 00 (133 m on; SG_PR's own graph)
    // against each frame as non-revisits.
    let graph = |k: usize| std::fs::read_to_string(graphs.join(format!("{k:06}.json"))).unwrap();
    let far = std::fs::read_to_string(other).unwrap();
    let mut pairs_json = Vec::new();
    for i in 0..4 {
        for j in i + 1..4 {
            pairs_json.push((graph(i), graph(j)));
        }
    }
    pairs_json.extend((0..4).map(|i| (graph(i), far.clone())));
    let body: Vec<String> = pairs_json
        .iter()
        .map(|(a, b)| format!(r#"{{"graph_1": {a}, "graph_2": {b}}}"#))
        .collect();
    let pairs_file = sc.file(
        "pairs.json",
        format!(r#"{{"pairs": [{}]}}"#, body.join(",")),
    );
    for (model, checkpoint) in [("slc", &slc), ("sgpr", &sgpr)] {
        let out = sc.path(&format!("scores-{model}.json"));
        xtask(&[
            "score",
            "--model",
            model,
            "--checkpoint",
            &path_str(checkpoint),
            "--pairs",
            &pairs_file,
            "--out",
            &path_str(&out),
        ]);
        let scores: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
        let scores: Vec<f64> = scores["scores"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        // Each released model calls the scans of one street one place and the street 133 m
        // on another, which a model that learned nothing (about 0.5 everywhere) would not.
        let (revisits, others) = scores.split_at(6);
        assert!(revisits.iter().all(|&p| p > 0.9), "{model}: {scores:?}");
        assert!(others.iter().all(|&p| p < 0.1), "{model}: {scores:?}");
    }
}

#[test]
fn odometry_follows_the_real_frames_with_and_without_semantics() {
    let Some((dataset, sc)) = real_and_scratch() else {
        return;
    };
    let dataset = path_str(&dataset);
    let mut forward = Vec::new();
    for variant in [None, Some("--no-semantics")] {
        let out = sc.path("odometry.txt");
        let out_str = path_str(&out);
        let mut args = vec![
            "odometry",
            "--dataset",
            &dataset,
            "--sequence",
            "00",
            "--out",
            &out_str,
        ];
        args.extend(variant);
        xtask(&args);
        let metrics: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(sc.path("odometry.txt.json")).unwrap())
                .unwrap();
        assert_eq!(metrics["frames"], 4);
        // KITTI's reference poses have the car at a constant 0.86 m a frame over the
        // first ~15 frames of 00, where the scans show it speeding up from 0.69 m (the
        // poles shift 0.689, 1.392 and 2.116 m by frames 1-3; SemanticKITTI's own poses:
        // 0.673, 1.375, 2.086): against the reference the ATE is 0.17 m, however good the
        // odometry.
        let rmse = metrics["ate"]["rmse"].as_f64().unwrap();
        assert!(rmse < 0.2, "{variant:?}: ATE {rmse} m");
        let poses = semgraph::poses::read_poses(&out).unwrap();
        forward.push(poses.iter().map(|p| p.translation.z).collect::<Vec<_>>());
    }
    // Both variants follow the poles' 0.69 m a frame, to within 3 cm.
    for (k, poles) in [(1, 0.689), (2, 1.392), (3, 2.116)] {
        for f in &forward {
            assert!((f[k] - poles).abs() < 0.03, "frame {k}: {f:?}");
        }
    }
}

#[test]
fn a_real_scan_renders() {
    let Some((dataset, sc)) = real_and_scratch() else {
        return;
    };
    let png = sc.path("scan.png");
    let (dataset, png_str) = (path_str(&dataset), path_str(&png));
    let args = [
        "render",
        "--dataset",
        &dataset,
        "--sequence",
        "00",
        "--frame",
        "0",
        "--out",
        &png_str,
    ];
    let out = xtask(&args);
    // All 124,668 points of the scan are drawn.
    let said =
        String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr);
    assert!(said.contains("124668 points"), "{said}");
    let bytes = std::fs::read(&png).unwrap();
    assert!(bytes.starts_with(b"\x89PNG") && bytes.len() > 10_000);
}

#[test]
fn damaged_real_input_gets_the_errors_of_simulated_input() {
    let Some((dataset, sc)) = real_and_scratch() else {
        return;
    };
    let copy = sc.path("real/sequences/00");
    for dir in ["velodyne", "labels"] {
        std::fs::create_dir_all(copy.join(dir)).unwrap();
    }
    let source = dataset.join("sequences/00");
    for file in ["calib.txt", "poses.txt", "times.txt"] {
        std::fs::copy(source.join(file), copy.join(file)).unwrap();
    }
    for frame in 0..4 {
        for (dir, ext) in [("velodyne", "bin"), ("labels", "label")] {
            let name = format!("{dir}/{frame:06}.{ext}");
            std::fs::copy(source.join(&name), copy.join(&name)).unwrap();
        }
    }
    let graphs = |out: &str| xtask_fails(&graphs_args(&sc.at("real"), &sc.at(out))).1;
    // A scan cut mid-point, then a label file one label short.
    let bin = copy.join("velodyne/000001.bin");
    let bytes = std::fs::read(&bin).unwrap();
    std::fs::write(&bin, &bytes[..bytes.len() - 7]).unwrap();
    let err = graphs("g1");
    assert!(
        err.contains("000001.bin") && err.contains("not a multiple of 16"),
        "{err}"
    );
    std::fs::write(&bin, &bytes).unwrap();
    let label = copy.join("labels/000002.label");
    let labels = std::fs::read(&label).unwrap();
    std::fs::write(&label, &labels[..labels.len() - 4]).unwrap();
    let err = graphs("g2");
    assert!(
        err.contains("000002.label") && err.contains("labels for"),
        "{err}"
    );
    // What was written is whole: no temporary file is left behind.
    for out in ["g1", "g2"] {
        let partial: Vec<PathBuf> = files_under(&sc.path(out))
            .into_iter()
            .filter(|f| {
                f.file_name()
                    .is_some_and(|n| n.to_string_lossy().contains("tmp"))
            })
            .collect();
        assert!(partial.is_empty(), "{partial:?}");
    }
}
