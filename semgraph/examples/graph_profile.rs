//! Builds one scan's graph `RUNS` times (default 1) and prints the median time, for profilers:
//! the benches' seeded 120k-point scan, or a `.bin` + `.label` pair given after `RUNS`.
//!
//! `valgrind --tool=callgrind --toggle-collect='semgraph::graph_builder::build_graph'
//! target/release/examples/graph_profile 0 [SCAN.bin SCAN.label]`

use semgraph::{GraphConfig, LabelledScan, build_graph};
use std::path::Path;

fn main() -> Result<(), semgraph::Error> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let runs: usize = args.first().and_then(|a| a.parse().ok()).unwrap_or(1);
    let scan = match (args.get(1), args.get(2)) {
        (Some(bin), Some(label)) => LabelledScan::read(Path::new(bin), Path::new(label))?,
        _ => semgraph::synthetic::suburban_scan(120_000, 1),
    };
    let config = GraphConfig::default();
    let mut graph = build_graph(&scan, &config, None);
    if let Ok(path) = std::env::var("DUMP") {
        std::fs::write(path, format!("{graph:?}")).expect("dump");
    }
    let mut times = Vec::with_capacity(runs);
    for _ in 0..runs {
        let start = std::time::Instant::now();
        graph = std::hint::black_box(build_graph(&scan, &config, None));
        times.push(start.elapsed().as_secs_f64() * 1e3);
    }
    times.sort_by(f64::total_cmp);
    eprintln!(
        "{} points: {} nodes, {} edges; median of {runs} runs {:.2} ms",
        scan.scan.len(),
        graph.nodes.len(),
        graph.edges.len(),
        times.get(runs / 2).copied().unwrap_or(f64::NAN)
    );
    Ok(())
}
