//! Class-map files: `ClassMap::from_json_str`, then every raw label looked up.
#![no_main]

use libfuzzer_sys::fuzz_target;
use semgraph::ClassMap;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data)
        && let Ok(map) = ClassMap::from_json_str(Path::new("classes.json"), text)
    {
        for raw in [0u16, 1, 10, 40, 50, 70, 80, 252, 259, 999, u16::MAX] {
            let _ = (map.learning_class(raw), map.node_class(raw), map.is_dynamic(raw));
        }
    }
});
