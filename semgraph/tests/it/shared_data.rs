//! Checks against the real data in `../shared` (skipped with a message when it is absent).

use semgraph::pairs::{
    PairGeneration, PairThresholds, generate_pairs, label_pairs, read_pair_list,
};
use semgraph::poses::read_poses;
use std::collections::BTreeSet;
use std::path::PathBuf;

/// The shared data folder, or `None` (with a message) when it is absent.
fn shared() -> Option<PathBuf> {
    semgraph::shared::shared_path_for_test("kitti").map(|kitti| kitti.join(".."))
}

#[test]
fn published_pair_lists_get_the_labels_their_distances_say() {
    let Some(shared) = shared() else { return };
    for seq in ["01", "02", "03", "04", "05", "06", "07", "08", "09", "10"] {
        let poses = read_poses(&shared.join(format!("kitti/poses/{seq}.txt"))).unwrap();
        let list_path = shared.join(format!("kitti/pair_lists/{seq}.txt"));
        let list = read_pair_list(&list_path).unwrap();
        let set = label_pairs(
            &list_path.display().to_string(),
            &list,
            &poses,
            PairThresholds::default(),
        )
        .unwrap();
        eprintln!(
            "{seq}: {} pairs, {} positives, {} negatives",
            list.len(),
            set.positives(),
            set.negatives()
        );
        assert_eq!(
            set.ambiguous, 0,
            "{seq}: every published pair is a revisit or a non-revisit"
        );
        assert_eq!(set.positives() + set.negatives(), list.len());
        assert!(set.positives() > 0 && set.negatives() > 0, "{seq}");
        // The published positives are the frame pairs within 3 m (the same frame included),
        // which is what `generate_pairs` lists as its revisits: all of them for 01 and 04-10,
        // all but 70 (02) and 17 (03).
        let published: BTreeSet<(usize, usize)> = set
            .pairs
            .iter()
            .filter(|p| p.positive)
            .map(|p| (p.i.min(p.j), p.i.max(p.j)))
            .collect();
        let generated = generate_pairs(
            &poses,
            &PairGeneration {
                negatives_per_positive: 0.0,
                ..Default::default()
            },
        );
        let all: BTreeSet<(usize, usize)> = generated.pairs.iter().map(|p| (p.i, p.j)).collect();
        assert!(
            published.is_subset(&all),
            "{seq}: a published positive is not within 3 m"
        );
        let missing = all.len() - published.len();
        assert!(
            missing * 100 <= all.len(),
            "{seq}: {missing} of {} revisits not published",
            all.len()
        );
    }
}

#[test]
fn reference_graphs_load_unchanged() {
    let Some(shared) = shared() else { return };
    for name in ["00_000000", "00_000003", "00_000250"] {
        let path = shared.join(format!("reference/graphs/{name}.json"));
        let graph = semgraph::graph_file::read_graph(&path).unwrap();
        let raw: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        let nodes = raw["nodes"].as_array().unwrap();
        assert_eq!(graph.nodes.len(), nodes.len());
        for (node, (class, center)) in graph
            .nodes
            .iter()
            .zip(nodes.iter().zip(raw["centers"].as_array().unwrap()))
        {
            assert_eq!(i64::from(node.class), class.as_i64().unwrap());
            for k in 0..3 {
                assert!((f64::from(node.centroid[k]) - center[k].as_f64().unwrap()).abs() < 1e-5);
            }
        }
        let pose = graph.pose.expect("reference graphs carry a pose");
        let row = semgraph::poses::pose_to_row(&pose);
        for (a, b) in row.iter().zip(raw["pose"].as_array().unwrap()) {
            assert!((a - b.as_f64().unwrap()).abs() < 1e-6);
        }
    }
}

/// The real scans of `kitti/real` (SemanticKITTI 00, frames 0 and 3, ground-truth labels)
/// through `build_graph` against SG_PR's released `data_process/gen_label_graph.py`
/// (kxhit/SG_PR ec94d96), whose output on these two frames was computed with a Python port
/// of it: nodes per class (car, ..., traffic-sign) and edges.
///
/// Not against `reference/graphs`: those were made from RangeNet++ predicted labels, which
/// `../shared` does not hold (see issue 26's notes).
#[test]
fn real_scans_give_the_graphs_of_sg_prs_released_builder() {
    let Some(shared) = shared() else { return };
    let sequence = semgraph::dataset::SequenceDir::new(&shared.join("kitti/real"), "00");
    let released: [(usize, [usize; 12], usize); 2] = [
        (0, [11, 0, 0, 3, 0, 5, 1, 9, 6, 1, 2, 1], 72),
        (3, [12, 0, 0, 5, 0, 6, 1, 9, 6, 1, 2, 1], 94),
    ];
    for (frame, per_class, edges) in released {
        let scan = sequence.read_frame(frame).unwrap();
        let graph = semgraph::build_graph(&scan, &semgraph::GraphConfig::default(), None);
        let mut counts = [0usize; 12];
        for node in &graph.nodes {
            counts[usize::from(node.class)] += 1;
        }
        assert_eq!(counts, per_class, "frame {frame}: nodes per class");
        assert_eq!(graph.edges.len(), edges, "frame {frame}: edges");
        // The other rule joins more pairs: closest points are never farther apart.
        let closest = semgraph::GraphConfig {
            edge_rule: semgraph::EdgeRule::ClosestPoints,
            ..semgraph::GraphConfig::default()
        };
        assert!(semgraph::build_graph(&scan, &closest, None).edges.len() > edges);
    }
}
