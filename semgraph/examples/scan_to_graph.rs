//! A labelled SemanticKITTI scan (`.bin` + `.label`) to its semantic graph, written as an
//! SG_PR-format JSON file.
//!
//! `cargo run -p semgraph --example scan_to_graph [SCAN.bin SCAN.label [OUT.json]]`; without
//! files it writes a seeded synthetic street scan to a temporary folder and uses that.

use semgraph::graph_file::{read_graph, write_graph};
use semgraph::labels::write_labels;
use semgraph::{GraphConfig, LabelledScan, build_graph};
use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let temporary = tempfile::tempdir()?;
    let args: Vec<PathBuf> = std::env::args().skip(1).map(PathBuf::from).collect();
    let (bin, label) = match (args.first(), args.get(1)) {
        (Some(bin), Some(label)) => (bin.clone(), label.clone()),
        _ => {
            let scan = semgraph::synthetic::suburban_scan(60_000, 7);
            let (bin, label) = (
                temporary.path().join("000000.bin"),
                temporary.path().join("000000.label"),
            );
            scan.scan.write(&bin)?;
            write_labels(&label, &scan.labels)?;
            (bin, label)
        }
    };
    let out = args
        .get(2)
        .cloned()
        .unwrap_or_else(|| temporary.path().join("000000.json"));

    // Every reader checks its input and names the file in its error.
    let scan = LabelledScan::read(&bin, &label)?;
    // SemanticKITTI's classes, clustering and 5 m edges, as the paper builds its graphs.
    let config = GraphConfig::default();
    let graph = build_graph(&scan, &config, None);
    write_graph(&out, &graph)?;

    println!(
        "{}: {} points -> {} nodes, {} edges, written to {}",
        bin.display(),
        scan.scan.len(),
        graph.nodes.len(),
        graph.edges.len(),
        out.display()
    );
    for node in graph.nodes.iter().take(3) {
        let class = &config.class_map.node_classes()[usize::from(node.class)].name;
        let c = node.centroid;
        println!(
            "  {class} at ({:.1}, {:.1}, {:.1}) m, {} points",
            c.x, c.y, c.z, node.point_count
        );
    }
    assert_eq!(read_graph(&out)?.nodes.len(), graph.nodes.len());
    Ok(())
}
