//! A miniature reproduction end to end: two generated worlds, every table's stages, the
//! trained model checked against the chance level of its pairs; then a resumed run.

use crate::common::brute_force_max_f1;
use burn::backend::Autodiff;
use semgat::CpuBackend;
use semgraph::batch::graph_path;
use semgraph::graph_file::read_graph;
use std::path::Path;
use xtask::pipeline::measured::Protocol;
use xtask::pipeline::{Budget, ReproduceConfig, Split, TrajectoryBudget, reproduce};

/// Two sequences (training 01, test 08) and the validation sequence, every 20th frame, the
/// paper's model and SGPR, a short schedule; no ablation or node-count models; the first 40
/// frames of 08 driven for the ATE tables.
fn miniature(out: &Path) -> ReproduceConfig {
    let mut config = ReproduceConfig::quick(out);
    config.split = Split {
        train: vec!["01".into()],
        validation: "11".into(),
        test: vec!["08".into()],
    };
    config.budget = Budget {
        stride: 20,
        node_counts: Vec::new(),
        sweeps: false,
        trajectories: TrajectoryBudget {
            sequences: vec!["08".into()],
            frames: Some(40),
        },
        ..Budget::quick()
    };
    config
}

#[test]
fn a_miniature_reproduction_beats_chance_on_held_out_places_and_resumes() {
    let dir = tempfile::tempdir().unwrap();
    let config = miniature(dir.path());
    let device = Default::default();
    let run = reproduce::<Autodiff<CpuBackend>>(&config, &device, &|_, _, _| {}).unwrap();
    eprintln!("stage seconds: {:?}", run.seconds);

    // Held-out places: the drives of 01 and 08 both start at the origin, in worlds of their
    // own, so the scans taken at the same pose (up to the body's few-millimetre vibration)
    // see different places.
    let graphs = dir.path().join("graphs/clean");
    let first = |s: &str| read_graph(&graph_path(&graphs, s, 0)).unwrap();
    let (train, test) = (first("01"), first("08"));
    let (a, b) = (train.pose.unwrap(), test.pose.unwrap());
    assert!((a.translation.vector - b.translation.vector).norm() < 0.05);
    assert_ne!(
        train.nodes, test.nodes,
        "the same place in training and test"
    );

    // The paper's model learned revisits: on the true revisits (at least 100 frames apart)
    // it beats a constant score by a clear margin.
    let ours = run
        .measured
        .evaluation("ours", "08", Protocol::RevisitsOnly)
        .expect("revisits in the test sequence");
    assert!(ours.positives >= 10, "{ours:?}");
    assert!(ours.max_f1 >= ours.chance.max_f1 + 0.1, "{ours:?}");
    assert!(ours.roc_auc >= 0.75, "{ours:?}");

    let r = &run.results;
    for key in [
        "max_f1.ours.08",
        "max_f1.ours.mean",
        "max_f1.sgpr.08",
        "max_f1.sc.08",
        "max_f1.isc.08",
        "max_f1.ours-rn.08",
        "max_f1_revisits.ours.08",
        "robustness.rotation.ours.08",
        "robustness.occlusion.sc.CMP",
        "chance.08",
        "model_size_bytes",
        "graphs_per_second",
        "max_f1_ssc.ours.08",
        "max_f1_ssc.ssc.mean",
        "max_f1_ssc.chance.08",
        "ep_ssc.sc.08",
        "ep_ssc.chance.08",
        "max_f1.ssc.08",
        "max_f1.ssc-rn.08",
        "retrieval.ours.08.max_f1",
        "retrieval.sgpr-rn.mean.recall_at_p100",
        "retrieval.ssc.08.recall_at_1",
        "retrieval.sc.mean.recall_at_5",
        "retrieval.isc.08.ep",
        "retrieval.chance.08.max_f1",
        "retrieval.chance.mean.recall_at_5",
        "max_f1_ssc.vsg.08",
        "retrieval.vsg.08.recall_at_1",
        "retrieval.verify-only.mean.max_f1",
        "max_f1_ssc.signature-only.08",
        "false_loops.vsg.08",
        "loop_closure_ate.vsg.08",
        "odometry_ate.ours.08",
        "odometry_ate.isc-loam.08",
        "loop_closure_ate.ours.08",
        "scans_per_second.isc-loam.08",
    ] {
        let v = r.get(key).unwrap_or_else(|| panic!("no {key} in {r:?}"));
        assert!(v.is_finite(), "{key}: {v}");
    }
    // The table's number is the raw scores' max F1, recomputed here by brute force.
    let scores = semeval::read_scores(&dir.path().join("scores/ours/08.csv")).unwrap();
    let brute_force_max_f1 = brute_force_max_f1(&scores);
    assert!(
        (r["max_f1.ours.08"] - brute_force_max_f1).abs() < 1e-12,
        "{} against {brute_force_max_f1}",
        r["max_f1.ours.08"]
    );
    for file in [
        "tables.md",
        "results.json",
        "log.jsonl",
        "plots/08.png",
        "plots/08.svg",
        "scores/ours/08.csv",
        "scores/sgpr-rn/08.csv",
        "scores/isc-occlusion/08.csv",
        "scores/ssc-rn/08.csv",
        "scores-ssc/ours/08.csv",
        "scores-ssc/ssc/08.csv",
        "retrieval/ours-rn/08.csv",
        "retrieval/sc/08.csv",
        "pairs/ssc/08.txt",
        "plots/08-ssc.png",
        "plots/08-retrieval.svg",
        "models/ours/model.mpk",
        "trajectories/08/ours/optimized.txt",
        "trajectories/08/isc-loam/graph.g2o",
        "trajectories/08/vsg/loops.json",
        "models/vsg-network/model.mpk",
        "pairs/revisits/01.txt",
        "scores-revisits/vsg/11.csv",
    ] {
        assert!(dir.path().join(file).is_file(), "{file}");
    }
    // Under SSC's protocol the revisits are more than 50 frames apart and each has 100
    // non-revisits: a constant score gets 2/102. Scan Context, which needs no training,
    // ranks them far above that; so does Semantic Scan Context.
    let chance = r["max_f1_ssc.chance.08"];
    assert!((chance - 2.0 / 102.0).abs() < 0.002, "{chance}");
    for method in ["sc", "ssc", "vsg"] {
        let v = r[&format!("max_f1_ssc.{method}.08")];
        assert!(v > chance + 0.2, "{method}: {v} against chance {chance}");
        let recall = r[&format!("retrieval.{method}.08.recall_at_1")];
        let random = r["retrieval.chance.08.recall_at_1"];
        assert!(
            recall > random + 0.2,
            "{method}: recall@1 {recall}, a random candidate {random}"
        );
    }
    let written: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("results.json")).unwrap())
            .unwrap();
    assert_eq!(written["chance.08"], r["chance.08"]);
    // Every system tracked the 40 frames (about 30 m): a lost odometry drifts metres off.
    assert_eq!(run.trajectories.len(), 3);
    for t in &run.trajectories {
        assert_eq!(t.frames, 40, "{t:?}");
        assert!(t.ate_odometry < 0.2, "{t:?}");
    }
    let tables = std::fs::read_to_string(dir.path().join("tables.md")).unwrap();
    assert!(tables.contains("Odometry ATE (m)"), "{tables}");
    assert!(tables.contains("This is the quick run"), "{tables}");
    assert!(tables.contains("| chance |"), "{tables}");
    assert!(tables.contains("SSC's protocol"), "{tables}");
    assert!(
        tables.contains("Retrieval: means over the test sequences"),
        "{tables}"
    );
    // The scans were deleted once their graphs and descriptors were made.
    assert!(!dir.path().join("dataset/sequences/08/velodyne").exists());

    // A second run reuses every stage and measures the same numbers.
    let again = reproduce::<Autodiff<CpuBackend>>(&config, &device, &|_, _, _| {}).unwrap();
    let same = |k: &str| again.results[k] == r[k];
    assert!(same("max_f1.ours.08") && same("max_f1.sc.08") && same("chance.08"));
    assert!(same("max_f1_ssc.ssc.08") && same("retrieval.ours.08.recall_at_1"));
    assert!(again.seconds["train"] < 1.0, "{:?}", again.seconds);
    assert!(again.seconds["trajectories"] < 1.0, "{:?}", again.seconds);
    // Read back from metrics.json (serde_json's float parsing may move the last bit).
    assert_eq!(again.trajectories.len(), run.trajectories.len());
    for (a, b) in again.trajectories.iter().zip(&run.trajectories) {
        assert_eq!(
            (a.frames, a.loops, a.score_threshold),
            (b.frames, b.loops, b.score_threshold)
        );
        assert!(
            (a.ate_loop_closure - b.ate_loop_closure).abs() < 1e-12,
            "{a:?} {b:?}"
        );
    }

    // A model whose settings file is missing (a kill between the model's files and its
    // settings, written last) is saved again from its finished training, not refused.
    let settings = dir.path().join("models/ours/settings.json");
    std::fs::remove_file(&settings).unwrap();
    // So is a model whose record is missing beside its settings (deleted by hand).
    let record = dir.path().join("models/sgpr/model.mpk");
    std::fs::remove_file(&record).unwrap();
    let third = reproduce::<Autodiff<CpuBackend>>(&config, &device, &|_, _, _| {}).unwrap();
    assert!(settings.is_file());
    assert!(record.is_file());
    assert_eq!(third.results["max_f1.ours.08"], r["max_f1.ours.08"]);
    assert_eq!(third.results["max_f1.sgpr.08"], r["max_f1.sgpr.08"]);
}
