//! SG_PR graph JSON: `graph_from_json_str`, then the graph laid out as the networks' input.
#![no_main]

use libfuzzer_sys::fuzz_target;
use semgraph::graph_file::graph_from_json_str;
use semgraph::{InputConfig, ModelInput};
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data)
        && let Ok(graph) = graph_from_json_str(Path::new("graph.json"), text)
    {
        let _ = ModelInput::from_graph(&graph, &InputConfig::default(), 7);
    }
});
