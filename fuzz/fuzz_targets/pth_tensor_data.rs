//! `.pth` tensor data: the released SGPR checkpoint with one tensor record
//! (`archive/data/N`, chosen by the input's first byte) replaced by the rest of the input,
//! written back as a valid zip (every CRC right, so the records reach the tensor reader),
//! then `inference::load_checkpoint` for the SGPR baseline. A record of another length is a
//! shape or format error; a record of the right length loads, and must then hold only
//! finite values (the loader refuses NaN and infinities, naming the tensor): a loaded model
//! with a value that is not finite is a crash.
//!
//! The checkpoint is read from `$SEMLOOP_SHARED/reference/checkpoints/sgpr_model.pth`
//! (default `../shared`); it is never copied into the repository.
#![no_main]

#[path = "../common/caught_panics.rs"]
mod caught_panics;

use libfuzzer_sys::fuzz_target;
use semgat::inference::{CpuBackend, load_checkpoint};
use semgat::{ModelKind, checkpoint};
use std::io::{Read, Write};
use std::sync::OnceLock;

/// The released checkpoint's records, in archive order, and the indices of its tensors.
struct Template {
    records: Vec<(String, Vec<u8>)>,
    tensors: Vec<usize>,
    dir: tempfile::TempDir,
}

fn template() -> &'static Template {
    static TEMPLATE: OnceLock<Template> = OnceLock::new();
    TEMPLATE.get_or_init(|| {
        caught_panics::install();
        let path = semgraph::shared::shared_dir().join("reference/checkpoints/sgpr_model.pth");
        let file = std::fs::File::open(&path)
            .unwrap_or_else(|e| panic!("{}: {e} (set SEMLOOP_SHARED)", path.display()));
        let mut archive = zip::ZipArchive::new(file).expect("the released checkpoint");
        let records: Vec<(String, Vec<u8>)> = (0..archive.len())
            .map(|i| {
                let mut record = archive.by_index(i).expect("a record");
                let mut bytes = Vec::new();
                record.read_to_end(&mut bytes).expect("a record's bytes");
                (record.name().to_string(), bytes)
            })
            .collect();
        let tensors = (0..records.len())
            .filter(|&i| records[i].0.contains("/data/"))
            .collect();
        Template {
            records,
            tensors,
            dir: tempfile::tempdir().expect("a scratch directory for the fuzz target"),
        }
    })
}

fuzz_target!(|data: &[u8]| {
    let t = template();
    let Some((&pick, tensor)) = data.split_first() else {
        return;
    };
    let replaced = t.tensors[usize::from(pick) % t.tensors.len()];
    let mut zip = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    let stored = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Stored);
    for (i, (name, bytes)) in t.records.iter().enumerate() {
        zip.start_file(name.as_str(), stored).expect("a record");
        let content = if i == replaced { tensor } else { bytes.as_slice() };
        zip.write_all(content).expect("a record's bytes");
    }
    let bytes = zip.finish().expect("the archive").into_inner();
    let path = t.dir.path().join("fuzz.pth");
    std::fs::write(&path, bytes).expect("the scratch file");
    let device = Default::default();
    if let Ok((model, _)) = load_checkpoint::<CpuBackend>(ModelKind::Sgpr, &path, &device) {
        let values = checkpoint::tensor_values(&model).expect("the loaded tensors");
        assert!(
            values.iter().flatten().all(|v| v.is_finite()),
            "a loaded model holds a value that is not finite"
        );
    }
});
