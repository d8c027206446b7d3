//! The PyTorch checkpoint reader: the bytes written to `fuzz.pth`, then
//! `inference::load_checkpoint` for the SGPR baseline (as `cargo xtask score` calls it).
//!
//! The reader turns a panic of burn-store's parser into `Error::CheckpointFormat`
//! (`catch_unwind`); libfuzzer-sys's panic hook would abort on it first, so the hook is
//! replaced by one that only counts: a panic that escapes the reader still aborts (it leaves
//! the target through libfuzzer-sys's own `catch_unwind`) and is reported as a crash.
#![no_main]

use libfuzzer_sys::fuzz_target;
use semgat::ModelKind;
use semgat::inference::{CpuBackend, load_checkpoint};
use std::sync::OnceLock;
use std::sync::atomic::{AtomicUsize, Ordering};

static CAUGHT: AtomicUsize = AtomicUsize::new(0);

fn scratch() -> &'static tempfile::TempDir {
    static DIR: OnceLock<tempfile::TempDir> = OnceLock::new();
    DIR.get_or_init(|| {
        std::panic::set_hook(Box::new(|info| {
            if CAUGHT.fetch_add(1, Ordering::Relaxed) < 3 {
                eprintln!("panic inside the reader (caught as an error): {info}");
            }
        }));
        tempfile::tempdir().expect("a scratch directory for the fuzz target")
    })
}

fuzz_target!(|data: &[u8]| {
    let path = scratch().path().join("fuzz.pth");
    std::fs::write(&path, data).expect("the scratch file");
    let device = Default::default();
    let _ = load_checkpoint::<CpuBackend>(ModelKind::Sgpr, &path, &device);
});
