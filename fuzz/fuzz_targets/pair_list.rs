//! Pair lists: `pair_list_from_str`.
#![no_main]

use libfuzzer_sys::fuzz_target;
use semgraph::pairs::pair_list_from_str;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = pair_list_from_str(Path::new("pairs.txt"), text);
    }
});
