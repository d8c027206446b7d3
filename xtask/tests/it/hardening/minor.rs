//! Defect 11, the minor ones: a label file of only unknown class ids gave an empty graph
//! without a warning; a pair-list line with trailing garbage (`2 3 x`) was accepted; node
//! classes 12 to 255 (beyond the model's one-hot) and inverted boxes were scored. Now
//! `graphs` warns naming the label file, the pair-list reader refuses a column after the
//! pair that is not a number, and a graph is refused naming the node: an inverted box by
//! the graph reader, a class beyond the model's where a graph meets a model.

use super::{
    Scratch, args, graphs_args, pairs_json, refused, score_args, shared_checkpoint, succeeds,
};
use semgraph::Label;
use semgraph::labels::write_labels;

#[test]
fn graphs_warns_of_a_label_file_of_unknown_ids() {
    let sc = Scratch::new();
    write_labels(&sc.sequence().labels(1), &vec![Label::new(1234, 0); 600]).unwrap();
    let a = graphs_args(&sc, "g");
    let out = succeeds(&a);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("warning: 1 of the frames"), "{err}");
    assert!(
        err.contains("000001.label") && err.contains("semantickitti"),
        "{err}"
    );
}

#[test]
fn a_pair_list_line_with_trailing_garbage_is_refused() {
    let sc = Scratch::new();
    let list = sc.file("list.txt", "0 1\n2 3 x\n");
    let out = sc.path("pairs.txt");
    let mut a = args(&["pairs", "--dataset", &sc.at("data"), "--sequence", "00"]);
    a.extend(args(&["--list", &list, "--out", &super::s(&out)]));
    refused(
        &a,
        &["list.txt:2", "`x` after the frame pair is not a number"],
        &out,
    );
}

#[test]
fn a_node_class_beyond_the_model_and_an_inverted_box_are_refused() {
    let inverted = r#"{"nodes": [0], "centers": [[1, 2, 3]], "bboxes": [[2, 1, 0, 1, 0, 1]]}"#;
    let err = semgraph::graph_file::graph_from_json_str("g.json".as_ref(), inverted)
        .unwrap_err()
        .to_string();
    assert!(err.contains("g.json: node 0 has an inverted box"), "{err}");
    let Some(checkpoint) = shared_checkpoint("slc_fusion_best.pth") else {
        return;
    };
    let sc = Scratch::new();
    let out = sc.path("scores.json");
    for (graph, expected) in [
        (
            r#""nodes": [0, 12], "centers": [[1, 2, 3], [4, 5, 6]]"#,
            "node 1 has class 12",
        ),
        (
            r#""nodes": [255], "centers": [[1, 2, 3]]"#,
            "node 0 has class 255",
        ),
        (
            r#""nodes": [0], "centers": [[1, 2, 3]], "bboxes": [[2, 1, 0, 1, 0, 1]]"#,
            "node 0 has an inverted box: x_lo 2 > x_hi 1",
        ),
    ] {
        let pairs = sc.file("pairs.json", pairs_json(graph));
        let a = score_args(&super::s(&checkpoint), &pairs, &out);
        refused(&a, &["pairs.json", expected], &out);
    }
}
