//! g2o pose graphs: `graph_from_g2o` (the text as `read_g2o` gets it: UTF-8 or an error),
//! then the graph optimised, as a user of a g2o file does, with a few iterations.
#![no_main]

use libfuzzer_sys::fuzz_target;
use semreg::g2o::graph_from_g2o;
use semreg::{OptimizerConfig, optimize};
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data)
        && let Ok(mut graph) = graph_from_g2o(Path::new("graph.g2o"), text)
        // Larger graphs parse like small ones; the optimiser's cost is not what is fuzzed.
        && graph.poses.len() <= 64
    {
        let config = OptimizerConfig {
            iterations: 3,
            ..OptimizerConfig::default()
        };
        let _ = optimize(&mut graph, &config);
    }
});
