//! Shared helpers: where `../shared` is, and the reference files.

use std::path::PathBuf;

/// The shared data folder (`SEMLOOP_SHARED`, else `<workspace>/../shared`), when present.
pub fn shared() -> Option<PathBuf> {
    let dir = std::env::var_os("SEMLOOP_SHARED")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared"));
    if dir.join("reference").is_dir() {
        Some(dir)
    } else {
        eprintln!(
            "skipping: shared data not found at {} (set SEMLOOP_SHARED)",
            dir.display()
        );
        None
    }
}

/// A file under `shared/reference/`, when the shared folder is present.
pub fn reference(rel: &str) -> Option<PathBuf> {
    shared().map(|s| s.join("reference").join(rel))
}
