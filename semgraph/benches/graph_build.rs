//! Graph building and scan loading for a 120k-point scan, on one core.

use criterion::{Criterion, criterion_group, criterion_main};
use semgraph::{GraphConfig, LabelledScan, build_graph};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let scan = semgraph::synthetic::suburban_scan(120_000, 1);
    let config = GraphConfig::default();
    let graph = build_graph(&scan, &config, None);
    eprintln!(
        "120k-point scan: {} nodes, {} edges",
        graph.nodes.len(),
        graph.edges.len()
    );
    let vegetation: Vec<[f32; 3]> = scan
        .scan
        .xyz
        .iter()
        .zip(&scan.labels)
        .filter(|(_, l)| l.semantic() == 70)
        .map(|(p, _)| *p)
        .collect();
    let params = config.class_map.node_classes()[7].cluster;
    c.bench_function("euclidean_clusters vegetation 2 m", |b| {
        b.iter(|| semgraph::euclidean_clusters(black_box(&vegetation), &params))
    });
    c.bench_function("build_graph 120k points", |b| {
        b.iter(|| build_graph(black_box(&scan), &config, None))
    });

    let dir = tempfile::tempdir().expect("temp dir");
    let (bin, label) = (
        dir.path().join("000000.bin"),
        dir.path().join("000000.label"),
    );
    scan.scan.write(&bin).expect("write bin");
    semgraph::labels::write_labels(&label, &scan.labels).expect("write labels");
    c.bench_function("read 120k-point scan + labels", |b| {
        b.iter(|| LabelledScan::read(black_box(&bin), &label))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
