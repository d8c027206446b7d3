//! Checkpoints: bad files give typed errors naming the key or the file; the project's own
//! format round-trips and stays within the paper's model size.

use crate::common::{random_input, reference, rng};
use semgat::checkpoint::{load, load_pytorch, parameter_count, save};
use semgat::{
    ComparatorConfig, CpuBackend, EncoderConfig, Error, GraphBatch, ModelConfig, ModelKind,
    PoolingKind,
};
use std::path::Path;

fn slc() -> Option<std::path::PathBuf> {
    reference("checkpoints/slc_fusion_best.pth")
}

fn load_slc(path: &Path, config: &ModelConfig) -> semgat::Result<()> {
    load_pytorch::<CpuBackend>(ModelKind::Slc, path, config, &Default::default()).map(|_| ())
}

#[test]
fn a_file_that_is_not_a_zip_is_a_format_error_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("garbage.pth");
    std::fs::write(&path, b"definitely not a pytorch checkpoint").unwrap();
    match load_slc(&path, &ModelConfig::paper()) {
        Err(Error::CheckpointFormat { path: p, .. }) => assert_eq!(p, path),
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_truncated_checkpoint_is_a_format_error() {
    let Some(src) = slc() else { return };
    let bytes = std::fs::read(&src).unwrap();
    let dir = tempfile::tempdir().unwrap();
    for keep in [bytes.len() / 2, bytes.len() - 100, 64] {
        let path = dir.path().join(format!("truncated_{keep}.pth"));
        std::fs::write(&path, &bytes[..keep]).unwrap();
        match load_slc(&path, &ModelConfig::paper()) {
            Err(Error::CheckpointFormat { path: p, .. }) => assert_eq!(p, path),
            other => panic!("{keep} bytes: {other:?}"),
        }
    }
}

#[test]
fn a_missing_file_is_an_io_error_naming_it() {
    let path = Path::new("/nonexistent/semgat/model.pth");
    match load_slc(path, &ModelConfig::paper()) {
        Err(Error::Graph(semgraph::Error::Io { path: p, .. })) => assert_eq!(p, path),
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_wrong_shape_names_the_checkpoint_key() {
    let Some(path) = slc() else { return };
    // A model with 16-d graph vectors cannot take the 32-d checkpoint.
    let config = ModelConfig::new(
        EncoderConfig::paper().with_vector_size(16),
        ComparatorConfig::paper(),
    );
    match load_slc(&path, &config) {
        Err(Error::Shape {
            key,
            expected,
            found,
            ..
        }) => {
            assert!(key.contains('.') && !key.starts_with("encoder."), "{key}");
            assert_ne!(expected, found);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_missing_key_is_named_as_the_checkpoint_spells_it() {
    let Some(path) = slc() else { return };
    // SimGNN pooling needs `attention.weight_matrix`, which the paper's checkpoint lacks.
    let config = ModelConfig::new(
        EncoderConfig::paper().with_pooling(PoolingKind::SimGnn),
        ComparatorConfig::paper(),
    );
    match load_slc(&path, &config) {
        Err(Error::MissingKey { key, param, .. }) => {
            assert_eq!(key, "attention.weight_matrix");
            assert_eq!(param, "encoder.pooling.weight_matrix");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn an_unexpected_key_is_named() {
    let Some(path) = slc() else { return };
    // Without DIFF the model has no place for the checkpoint's difference matrix.
    let config = ModelConfig::new(
        EncoderConfig::paper(),
        ComparatorConfig::paper().with_diff(false),
    );
    match load_slc(&path, &config) {
        Err(Error::UnexpectedKey { key, .. }) => {
            assert_eq!(key, "tensor_network.difference_matrix")
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn own_format_round_trips_within_the_papers_size() {
    let Some(path) = slc() else { return };
    let device = Default::default();
    let config = ModelConfig::paper();
    let model = load_pytorch::<CpuBackend>(ModelKind::Slc, &path, &config, &device).unwrap();
    // The released file's 101,658 entries are 100,689 trainable values, 960 batch-norm
    // running statistics (both counted here) and 9 batch counters (torch only).
    assert_eq!(parameter_count(&model) + 9, 101_658);
    let dir = tempfile::tempdir().unwrap();
    let record = save(&model, &config, &dir.path().join("slc")).unwrap();
    let size = std::fs::metadata(&record).unwrap().len();
    eprintln!(
        "own record: {} bytes ({:.1} KiB)",
        size,
        size as f64 / 1024.0
    );
    assert!(size <= 426 * 1024, "{size} bytes");
    let (loaded, loaded_config) = load::<CpuBackend>(&dir.path().join("slc"), &device).unwrap();
    assert_eq!(loaded_config.to_string(), config.to_string());
    let mut r = rng(5);
    let inputs: Vec<_> = (0..4)
        .map(|i| random_input(&mut r, 50, 20 + i, false))
        .collect();
    let refs: Vec<_> = inputs.iter().collect();
    let batch = GraphBatch::<CpuBackend>::new(&refs, config.encoder.geometry, &device).unwrap();
    let a = model.encoder.forward(&batch);
    let b = loaded.encoder.forward(&batch);
    let diff: f32 = (a - b).abs().max().into_scalar();
    assert_eq!(diff, 0.0);
}

/// Found by the `own_checkpoint` fuzz target: burn's reader panicked ("Invalid id.") on a
/// record whose parameter id is not base32.
#[test]
fn a_record_with_a_damaged_parameter_id_is_a_record_error() {
    let dir = tempfile::tempdir().unwrap();
    let device = Default::default();
    let config = ModelConfig::paper();
    let model = config.init::<CpuBackend>(&device);
    let record = save(&model, &config, &dir.path().join("m")).unwrap();
    let mut bytes = std::fs::read(&record).unwrap();
    // MessagePack: the key "id" (fixstr 0xa2), then the id as a fixstr (0xa0 | length).
    let key = bytes.windows(3).position(|w| w == b"\xa2id").unwrap() + 3;
    assert_eq!(bytes[key] & 0xe0, 0xa0, "the id is a short string");
    let len = usize::from(bytes[key] & 0x1f);
    bytes[key + 1..key + 1 + len].fill(b'!');
    std::fs::write(&record, &bytes).unwrap();
    match load::<CpuBackend>(&dir.path().join("m"), &device) {
        Err(Error::Record { path, .. }) => assert_eq!(path, record),
        other => panic!("{:?}", other.map(|_| ())),
    }
}

#[test]
fn a_corrupt_own_record_is_a_record_error() {
    let dir = tempfile::tempdir().unwrap();
    let device = Default::default();
    let config = ModelConfig::paper();
    let model = config.init::<CpuBackend>(&device);
    let record = save(&model, &config, &dir.path().join("m")).unwrap();
    let bytes = std::fs::read(&record).unwrap();
    std::fs::write(&record, &bytes[..bytes.len() / 3]).unwrap();
    match load::<CpuBackend>(&dir.path().join("m"), &device) {
        Err(Error::Record { path, .. }) => assert_eq!(path, record),
        other => panic!("{:?}", other.map(|_| ())),
    }
}
