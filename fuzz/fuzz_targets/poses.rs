//! `poses.txt`: `poses_from_str` (the text as `read_poses` gets it: UTF-8 or an error).
#![no_main]

use libfuzzer_sys::fuzz_target;
use semgraph::poses::poses_from_str;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = poses_from_str(Path::new("poses.txt"), text);
    }
});
