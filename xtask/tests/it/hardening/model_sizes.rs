//! Defect 1: an impossible model size panicked `train` (`--node-num 0`: a one-hot of 0
//! channels; `vector_size 0`, `head_channels 0` or `3`, `num_classes 0`, `tensor_neurons 0`),
//! aborted it on a 4.8 GB allocation (`--node-num 100000000`), or trained it
//! (`attention_heads 7`, `dropout 2.0`, `k 0`, a comparator of another vector size). Now
//! `ModelConfig::check` refuses each, naming the setting, before anything is built or
//! written.

use super::{Scratch, args, pairs_json, refused, score_args};

/// `train` with `extra` flags into `run/`; the graphs folder does not exist: the model is
/// refused before any graph is read.
fn train(sc: &Scratch, extra: &[&str]) -> Vec<String> {
    let mut a = args(&["train", "--dataset", &sc.at("data"), "--graphs"]);
    a.extend(args(&[&sc.at("graphs"), "--out", &sc.at("run")]));
    a.extend(args(&[
        "--train-sequences",
        "00",
        "--validation-sequence",
        "00",
    ]));
    a.extend(args(extra));
    a
}

#[test]
fn train_refuses_an_impossible_node_count_naming_the_flag() {
    let sc = Scratch::new();
    for n in ["0", "100000000"] {
        let a = train(&sc, &["--node-num", n]);
        refused(&a, &["--node-num", "encoder.node_num"], &sc.path("run"));
    }
}

#[test]
fn train_refuses_an_impossible_model_file_naming_the_setting() {
    let sc = Scratch::new();
    let paper = semgat::ModelConfig::paper().to_string();
    let cases: [(&str, &str, serde_json::Value); 10] = [
        ("encoder", "vector_size", 0.into()),
        ("encoder", "head_channels", 0.into()),
        ("encoder", "head_channels", 3.into()),
        ("encoder", "num_classes", 0.into()),
        ("encoder", "attention_heads", 0.into()),
        ("encoder", "attention_heads", 7.into()),
        ("encoder", "dropout", 2.0.into()),
        ("encoder", "k", 0.into()),
        ("comparator", "tensor_neurons", 0.into()),
        ("comparator", "vector_size", 16.into()),
    ];
    for (part, setting, value) in cases {
        let mut config: serde_json::Value = serde_json::from_str(&paper).unwrap();
        config[part][setting] = value.clone();
        let model = sc.file("model.json", config.to_string());
        let a = train(&sc, &["--model", &model]);
        let name = format!("{part}.{setting}");
        refused(&a, &["model.json", &name], &sc.path("run"));
    }
}

#[test]
fn score_refuses_an_own_checkpoint_of_an_impossible_model() {
    let sc = Scratch::new();
    let mut config: serde_json::Value =
        serde_json::from_str(&semgat::ModelConfig::paper().to_string()).unwrap();
    config["encoder"]["vector_size"] = 0.into();
    sc.file("own/model.json", config.to_string());
    sc.file("own/model.mpk", b"not reached");
    let pairs = sc.file(
        "pairs.json",
        pairs_json(r#""nodes": [0], "centers": [[1, 2, 3]]"#),
    );
    let out = sc.path("scores.json");
    let a = score_args(&sc.at("own/model"), &pairs, &out);
    refused(&a, &["own/model.json", "encoder.vector_size"], &out);
}

#[test]
fn reproduce_checks_every_model_before_any_work() {
    // A node count of 0 is refused by the flag's parser; the model check behind it (for a
    // configuration built in code) stops the run before anything is written.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let mut config = xtask::pipeline::ReproduceConfig::quick(&out);
    config.budget.node_counts = vec![0];
    let err = burn_reproduce(&config);
    assert!(
        err.contains("model setting `encoder.node_num` is 0"),
        "{err}"
    );
    assert!(crate::common::files_under(&out).is_empty());
}

/// The error of a reproduction of `config`.
fn burn_reproduce(config: &xtask::pipeline::ReproduceConfig) -> String {
    use burn::backend::Autodiff;
    let run = xtask::pipeline::reproduce::<Autodiff<semgat::CpuBackend>>(
        config,
        &Default::default(),
        &|_, _, _| {},
    );
    format!("{:#}", run.expect_err("a model of 0 nodes must be refused"))
}
