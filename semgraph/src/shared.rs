//! Where the project's reference data lives: `$SEMLOOP_SHARED`, else `../shared` beside the
//! workspace. Tools that need it skip with a message when it is absent; so do tests, except
//! under CI (`CI=true`), where a missing folder fails them.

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

/// For tests: [`shared_path_or_skip`], except under CI (the environment variable `CI` set to
/// `true`), where a missing path fails the test, so a CI run without the data cannot pass by
/// skipping.
///
/// # Panics
/// When `CI=true` and `relative` is not in the shared folder.
pub fn shared_path_for_test(relative: &str) -> Option<PathBuf> {
    let path = shared_path_or_skip(relative);
    if path.is_none() && std::env::var("CI").is_ok_and(|ci| ci == "true") {
        panic!(
            "CI=true: {} is required under CI (set SEMLOOP_SHARED to the shared data folder)",
            shared_dir().join(relative).display()
        );
    }
    path
}
