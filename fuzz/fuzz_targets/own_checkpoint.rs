//! The project's own checkpoint reader: `inference::load_checkpoint` on `stem.json` +
//! `stem.mpk`. The input is `[json length: u16 LE][json][mpk]`.
//!
//! Run once with `SEMLOOP_FUZZ_WRITE_SEED=<file>` to write a valid input (a freshly
//! initialised SGPR model saved by `checkpoint::save`) to `<file>` and exit; `fuzz/seeds.sh`
//! does this for the seed corpus.
//!
//! The reader turns a panic of burn's record reader (a damaged parameter id) into
//! `Error::Record` (`catch_unwind`): see `caught_panics`.
#![no_main]

#[path = "../common/caught_panics.rs"]
mod caught_panics;

use libfuzzer_sys::fuzz_target;
use semgat::inference::{CpuBackend, load_checkpoint};
use semgat::{ModelConfig, ModelKind, checkpoint};
use std::sync::OnceLock;

fn scratch() -> &'static tempfile::TempDir {
    static DIR: OnceLock<tempfile::TempDir> = OnceLock::new();
    DIR.get_or_init(|| {
        caught_panics::install();
        let dir = tempfile::tempdir().expect("a scratch directory for the fuzz target");
        if let Some(seed) = std::env::var_os("SEMLOOP_FUZZ_WRITE_SEED") {
            write_seed(dir.path(), seed.as_ref());
            std::process::exit(0);
        }
        dir
    })
}

fn write_seed(dir: &std::path::Path, seed: &std::path::Path) {
    let config = ModelConfig::sgpr();
    let model = config.init::<CpuBackend>(&Default::default());
    let stem = dir.join("seed");
    let record = checkpoint::save(&model, &config, &stem).expect("saving the seed model");
    let json = std::fs::read(stem.with_extension("json")).expect("the seed config");
    let mpk = std::fs::read(record).expect("the seed record");
    let len = u16::try_from(json.len()).expect("a config under 64 KiB");
    let mut bytes = len.to_le_bytes().to_vec();
    bytes.extend(json);
    bytes.extend(mpk);
    std::fs::write(seed, bytes).expect("the seed file");
}

fuzz_target!(|data: &[u8]| {
    let dir = scratch();
    let Some((len, rest)) = data.split_first_chunk::<2>() else {
        return;
    };
    let len = usize::from(u16::from_le_bytes(*len)).min(rest.len());
    let (json, mpk) = rest.split_at(len);
    let stem = dir.path().join("fuzz");
    std::fs::write(stem.with_extension("json"), json).expect("the scratch config");
    std::fs::write(stem.with_extension("mpk"), mpk).expect("the scratch record");
    let device = Default::default();
    let _ = load_checkpoint::<CpuBackend>(ModelKind::Sgpr, &stem, &device);
});
