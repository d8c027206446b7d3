//! `.bin` scans: `Scan::from_bytes`, then a graph built from the scan (all points `car`).
#![no_main]

use libfuzzer_sys::fuzz_target;
use semgraph::{GraphConfig, Label, LabelledScan, Scan, build_graph};
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let path = Path::new("fuzz.bin");
    let Ok(scan) = Scan::from_bytes(path, data) else {
        return;
    };
    let labels = vec![Label::new(10, 1); scan.len()];
    if let Ok(labelled) = LabelledScan::new(scan, labels, Path::new("fuzz.label")) {
        let _ = build_graph(&labelled, &GraphConfig::default(), None);
    }
});
