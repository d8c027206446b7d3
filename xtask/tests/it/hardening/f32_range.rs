//! Defect 3: a graph value finite in f64 but not in f32 (a centre of `1e39`) passed the
//! finiteness check, which ran before the cast: `score` wrote `"scores":[null,...]`, `train`
//! picked its best epoch on NaN (or said "training diverged", naming no file), `evaluate`
//! blamed the pair list. Now the graph reader checks after the cast, naming the file and
//! the node.

use super::{
    Scratch, args, graphs_args, pairs_json, refused, score_args, shared_checkpoint, succeeds,
};

/// Builds the scratch dataset's graphs into `graphs/` and puts `1e39` into frame 1's first
/// centre; returns that graph's path.
fn graphs_with_a_huge_centre(sc: &Scratch) -> String {
    succeeds(&graphs_args(sc, "graphs"));
    let path = sc.path("graphs/00/000001.json");
    let mut graph: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    graph["centers"][0][0] = serde_json::json!(1e39);
    std::fs::write(&path, graph.to_string()).unwrap();
    super::s(&path)
}

#[test]
fn score_refuses_a_centre_beyond_f32_naming_the_file_and_node() {
    let Some(checkpoint) = shared_checkpoint("slc_fusion_best.pth") else {
        return;
    };
    let sc = Scratch::new();
    let pairs = sc.file(
        "pairs.json",
        pairs_json(r#""nodes": [0, 1], "centers": [[0, 0, 0], [1e39, 0, 0]]"#),
    );
    let out = sc.path("scores.json");
    let a = score_args(&super::s(&checkpoint), &pairs, &out);
    refused(&a, &["pairs.json", "node 1", "32-bit float"], &out);
}

#[test]
fn train_refuses_a_validation_graph_beyond_f32_naming_the_file() {
    let sc = Scratch::new();
    let bad = graphs_with_a_huge_centre(&sc);
    let mut a = args(&[
        "train",
        "--dataset",
        &sc.at("data"),
        "--graphs",
        &sc.at("graphs"),
    ]);
    a.extend(args(&["--out", &sc.at("run"), "--train-sequences", "00"]));
    a.extend(args(&[
        "--validation-sequence",
        "00",
        "--epochs",
        "1",
        "--node-num",
        "4",
    ]));
    refused(&a, &[&bad, "node 0", "32-bit float"], &sc.path("run"));
}

#[test]
fn evaluate_blames_the_graph_not_the_pair_list() {
    let Some(checkpoint) = shared_checkpoint("sgpr_model.pth") else {
        return;
    };
    let sc = Scratch::new();
    let bad = graphs_with_a_huge_centre(&sc);
    let list = sc.file("list.txt", "0 0\n1 1\n0 2\n");
    let out = sc.path("eval");
    let mut a = args(&["evaluate", "--method", "network", "--pairs", &list]);
    a.extend(args(&[
        "--checkpoint",
        &super::s(&checkpoint),
        "--model",
        "sgpr",
    ]));
    a.extend(args(&[
        "--graphs",
        &sc.at("graphs/00"),
        "--out",
        &super::s(&out),
    ]));
    refused(&a, &[&bad, "node 0", "32-bit float"], &out);
}
