//! `.label` files: `labels_from_bytes`, then a graph built from a line of points carrying
//! those labels (every raw class and instance id the bytes hold reaches the builder).
#![no_main]

use libfuzzer_sys::fuzz_target;
use semgraph::labels::labels_from_bytes;
use semgraph::{GraphConfig, LabelledScan, Scan, build_graph};
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let path = Path::new("fuzz.label");
    let Ok(labels) = labels_from_bytes(path, data) else {
        return;
    };
    let mut scan = Scan::default();
    for i in 0..labels.len() {
        let t = i as f32 * 0.05;
        scan.xyz.push([5.0 + t, (t * 3.0).sin(), 0.1 * (i % 7) as f32]);
        scan.remission.push(0.5);
    }
    if let Ok(labelled) = LabelledScan::new(scan, labels, path) {
        let _ = build_graph(&labelled, &GraphConfig::default(), None);
    }
});
