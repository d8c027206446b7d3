//! Model configuration JSON (an ablation's `--model` file, an own checkpoint's `stem.json`):
//! `checkpoint::config_from_json_str`, which parses and checks it (`ModelConfig::check`);
//! then, for a configuration it accepts, the model is built and run on two small graphs
//! (encode and compare), so that a configuration the check lets through but the model
//! cannot take (a panic, an abort on an allocation) is a crash.
//!
//! Accepted configurations larger than the fuzzer can build thousands of times a second
//! (above 64 nodes, widths above 64, more than 4 graph layers) are checked but not built:
//! the bounds themselves are unit-tested (`semgat/src/model_check.rs`).
//!
//! Run once with `SEMLOOP_FUZZ_WRITE_SEED=<dir>` to write the JSON of the published models
//! and the ablations' building blocks to `<dir>` and exit (`fuzz/seeds.sh`).
#![no_main]

use libfuzzer_sys::fuzz_target;
use semgat::inference::CpuBackend;
use semgat::{Geometry, ModelConfig, checkpoint};
use semgraph::{InputConfig, ModelInput};
use std::path::Path;
use std::sync::Once;

/// Writes the seeds when asked (once, before the first input).
fn seeds() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let Some(dir) = std::env::var_os("SEMLOOP_FUZZ_WRITE_SEED") else {
            return;
        };
        let dir = Path::new(&dir);
        std::fs::create_dir_all(dir).expect("the seed folder");
        let mut fpfh = ModelConfig::paper();
        fpfh.encoder.geometry = Some(Geometry::Fpfh);
        let mut small = ModelConfig::paper();
        small.encoder.hidden = vec![8];
        small.encoder.vector_size = 8;
        small.comparator.vector_size = 8;
        small.encoder.node_num = 4;
        small.encoder.k = 2;
        for (name, config) in [
            ("paper", ModelConfig::paper()),
            ("sgpr", ModelConfig::sgpr()),
            ("fpfh", fpfh),
            ("small", small),
        ] {
            std::fs::write(dir.join(format!("{name}.json")), config.to_string())
                .expect("a seed file");
        }
        std::process::exit(0);
    });
}

/// Whether `config` is small enough to build at every input.
fn buildable(config: &ModelConfig) -> bool {
    let e = &config.encoder;
    let c = &config.comparator;
    let widths = e.hidden.iter().chain([&e.vector_size, &c.tensor_neurons, &c.bottleneck]);
    e.node_num <= 64 && e.hidden.len() <= 4 && widths.copied().all(|w| w <= 64)
}

fuzz_target!(|data: &[u8]| {
    seeds();
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(config) = checkpoint::config_from_json_str(Path::new("model.json"), text) else {
        return;
    };
    if !buildable(&config) {
        return;
    }
    let device = Default::default();
    let model = config.init::<CpuBackend>(&device);
    let layout = InputConfig {
        node_num: config.encoder.node_num,
        num_classes: config.encoder.num_classes,
    };
    let inputs: Vec<ModelInput> = semgraph::synthetic::random_graphs(2, 6, 7)
        .iter()
        .map(|g| ModelInput::from_graph(g, &layout, 1))
        .collect();
    // A geometry branch on FPFH reads descriptors the random graphs lack: an input error.
    if let Ok(vectors) = model.encoder.encode(&inputs, &config.encoder, 2, &device) {
        let scores = model
            .comparator
            .compare(&vectors[..1], &vectors[1..], &device)
            .expect("two vectors of the encoder's size compare");
        assert_eq!(scores.len(), 1);
    }
});
