//! Where the project's reference data lives: `$SEMLOOP_SHARED`, else `../shared` beside the
//! workspace. Tests and tools that need it skip with a message when it is absent.

use std::path::{Path, PathBuf};

/// The shared data folder: `$SEMLOOP_SHARED` when set, else `<workspace>/../shared`.
pub fn shared_dir() -> PathBuf {
    std::env::var_os("SEMLOOP_SHARED")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            // `<workspace>/semgraph` up two folders, so messages name the plain path.
            let crate_dir = Path::new(env!("CARGO_MANIFEST_DIR"));
            crate_dir
                .ancestors()
                .nth(2)
                .unwrap_or(crate_dir)
                .join("shared")
        })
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
