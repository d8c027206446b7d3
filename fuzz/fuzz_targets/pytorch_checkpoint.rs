//! The PyTorch checkpoint reader: the bytes written to `fuzz.pth`, then
//! `inference::load_checkpoint` for the SGPR baseline (as `cargo xtask score` calls it).
//!
//! The reader turns a panic of burn-store's parser into `Error::CheckpointFormat`
//! (`catch_unwind`): see `caught_panics`.
#![no_main]

#[path = "../common/caught_panics.rs"]
mod caught_panics;

use libfuzzer_sys::fuzz_target;
use semgat::ModelKind;
use semgat::inference::{CpuBackend, load_checkpoint};
use std::sync::OnceLock;

fn scratch() -> &'static tempfile::TempDir {
    static DIR: OnceLock<tempfile::TempDir> = OnceLock::new();
    DIR.get_or_init(|| {
        caught_panics::install();
        tempfile::tempdir().expect("a scratch directory for the fuzz target")
    })
}

fuzz_target!(|data: &[u8]| {
    let path = scratch().path().join("fuzz.pth");
    std::fs::write(&path, data).expect("the scratch file");
    let device = Default::default();
    let _ = load_checkpoint::<CpuBackend>(ModelKind::Sgpr, &path, &device);
});
