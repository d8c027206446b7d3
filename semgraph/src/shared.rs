//! Where the project's reference data lives: `$SEMLOOP_SHARED`, else `../shared` beside the
//! workspace. Tests and tools that need it skip with a message when it is absent.

use std::path::PathBuf;

/// The shared data folder: `$SEMLOOP_SHARED` when set, else `<workspace>/../shared`.
pub fn shared_dir() -> PathBuf {
    std::env::var_os("SEMLOOP_SHARED")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../shared")))
}

/// `relative` inside the shared folder when it exists; otherwise prints why the caller skips
/// and returns `None`.
pub fn shared_path_or_skip(relative: &str) -> Option<PathBuf> {
    let path = shared_dir().join(relative);
    if path.exists() {
        Some(path)
    } else {
        eprintln!(
            "skipped: {} not found (set SEMLOOP_SHARED to the shared data folder)",
            path.display()
        );
        None
    }
}
