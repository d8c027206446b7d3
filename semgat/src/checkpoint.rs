//! Checkpoints: the released PyTorch state dicts, and the project's own record format.

use crate::model::{Model, ModelConfig, ModelKind};
use crate::{Error, Result};
use burn::module::{Module, ModuleVisitor, Param};
use burn::prelude::*;
use burn::record::{FullPrecisionSettings, NamedMpkBytesRecorder, Record, Recorder};
use burn_store::{ApplyError, ModuleSnapshot, PytorchStore};
use std::path::{Path, PathBuf};

/// The renames from the checkpoint's keys to the model's parameter paths, as
/// `(regex, replacement)` pairs applied in order.
fn torch_to_model(kind: ModelKind) -> Vec<(String, String)> {
    let mut rules: Vec<(String, String)> = Vec::new();
    let mut rule = |from: String, to: String| rules.push((from, to));
    match kind {
        ModelKind::Slc => {
            for (torch, branch) in [
                ("geo_conv", "geometry"),
                ("center_conv", "centroid"),
                ("sem_conv", "semantic"),
            ] {
                let from = format!(r"^{torch}\.attention_conv_list\.(\d+)\.");
                rule(
                    format!(r"{from}0\."),
                    format!("encoder.{branch}.layers.$1.gat."),
                );
                rule(
                    format!(r"{from}1\."),
                    format!("encoder.{branch}.layers.$1.norm."),
                );
            }
            rule(
                r"^attention_fuse\.".into(),
                "encoder.fusion_attention.".into(),
            );
        }
        ModelKind::Sgpr => {
            rule(r"^module\.".into(), String::new());
            for (torch, branch) in [("dgcnn_s_conv", "centroid"), ("dgcnn_f_conv", "semantic")] {
                // SG_PR numbers its layers from 1.
                for layer in 1..=9 {
                    let from = format!(r"^{torch}{layer}\.");
                    let to = format!("encoder.{branch}.layers.{}.", layer - 1);
                    rule(format!(r"{from}0\."), format!("{to}edge."));
                    rule(format!(r"{from}1\."), format!("{to}norm."));
                }
            }
            rule(
                r"^dgcnn_conv_end\.0\.".into(),
                "encoder.fusion_conv.".into(),
            );
            rule(
                r"^dgcnn_conv_end\.1\.".into(),
                "encoder.fusion_conv.norm.".into(),
            );
        }
    }
    rule(
        r"^attention\.attention_layer\.".into(),
        "encoder.pooling.attention.".into(),
    );
    rule(
        r"^attention\.weight_matrix$".into(),
        "encoder.pooling.weight_matrix".into(),
    );
    rule(r"^tensor_network\.".into(), "comparator.".into());
    rule(
        r"^(fully_connected_first|scoring_layer)\.".into(),
        "comparator.$1.".into(),
    );
    rules
}

/// The checkpoint key that the model parameter `param` is read from (the inverse of the
/// renames); paths it does not know come back unchanged.
pub fn torch_key(kind: ModelKind, param: &str) -> String {
    let parts: Vec<&str> = param.split('.').collect();
    let norm_name = |rest: &[&str]| {
        rest.iter()
            .map(|p| match *p {
                "gamma" => "weight",
                "beta" => "bias",
                p => p,
            })
            .collect::<Vec<_>>()
            .join(".")
    };
    let key = match parts.as_slice() {
        ["encoder", branch, "layers", n, part, rest @ ..] => {
            let slot = if *part == "norm" { 1 } else { 0 };
            let rest = if *part == "norm" {
                norm_name(rest)
            } else {
                rest.join(".")
            };
            match (kind, *branch) {
                (ModelKind::Slc, b) => {
                    let torch = match b {
                        "geometry" => "geo_conv",
                        "centroid" => "center_conv",
                        _ => "sem_conv",
                    };
                    format!("{torch}.attention_conv_list.{n}.{slot}.{rest}")
                }
                (ModelKind::Sgpr, b) => {
                    let torch = if b == "centroid" {
                        "dgcnn_s_conv"
                    } else {
                        "dgcnn_f_conv"
                    };
                    let layer = n.parse::<usize>().map_or(0, |n| n + 1);
                    format!("{torch}{layer}.{slot}.{rest}")
                }
            }
        }
        ["encoder", "fusion_attention", rest @ ..] => format!("attention_fuse.{}", rest.join(".")),
        ["encoder", "fusion_conv", "norm", rest @ ..] => {
            format!("dgcnn_conv_end.1.{}", norm_name(rest))
        }
        ["encoder", "fusion_conv", rest @ ..] => format!("dgcnn_conv_end.0.{}", rest.join(".")),
        ["encoder", "pooling", "attention", rest @ ..] => {
            format!("attention.attention_layer.{}", rest.join("."))
        }
        ["encoder", "pooling", "weight_matrix"] => "attention.weight_matrix".into(),
        ["comparator", name] => format!("tensor_network.{name}"),
        ["comparator", rest @ ..] => rest.join("."),
        _ => return param.to_string(),
    };
    match kind {
        ModelKind::Sgpr => format!("module.{key}"),
        ModelKind::Slc => key,
    }
}

/// Loads a released PyTorch checkpoint (`slc_fusion_best.pth` or `sgpr_model.pth`) into a
/// model of configuration `config`, mapping the checkpoint's key names onto the model.
/// Every record of the archive is checked against its CRC-32 first (burn-store's reader
/// checks `data.pkl`'s but reads the tensor records in ranges, unchecked), and every loaded
/// value must be finite.
///
/// # Errors
/// [`semgraph::Error::Io`] when the file cannot be opened, [`Error::CheckpointFormat`] when it is
/// not a readable PyTorch file (not a zip, truncated, a record failing its CRC, bad pickle),
/// [`Error::Shape`] naming the key whose shape differs, [`Error::MissingKey`] naming a key the
/// model needs and the file lacks, [`Error::UnexpectedKey`] naming a key the model has no place
/// for, [`Error::Tensor`] naming a key whose values are not all finite.
pub fn load_pytorch<B: Backend>(
    kind: ModelKind,
    path: &Path,
    config: &ModelConfig,
    device: &B::Device,
) -> Result<Model<B>> {
    std::fs::metadata(path).map_err(|source| Error::io(path.to_path_buf(), source))?;
    check_archive(path)?;
    let mut store = PytorchStore::from_file(path)
        .allow_partial(true)
        .validate(false)
        .map_indices_contiguous(false);
    for (from, to) in torch_to_model(kind) {
        store = store.with_key_remapping(from, to);
    }
    let mut model = config.init::<B>(device);
    let format_error = |reason: String| Error::CheckpointFormat {
        path: path.to_path_buf(),
        reason,
    };
    // The reader's parser is not ours: turn a panic on a malformed file into an error too.
    let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        let result = model.load_from(&mut store);
        (model, result)
    }));
    let (model, result) = outcome.map_err(|_| format_error("the reader failed".into()))?;
    let result = result.map_err(|e| format_error(e.to_string()))?;
    if std::env::var_os("SEMGAT_DEBUG_KEYS").is_some() {
        eprintln!("{result}");
    }
    let to_key = |param: &str| torch_key(kind, param);
    if let Some(e) = result.errors.first() {
        return Err(match e {
            ApplyError::ShapeMismatch {
                path: p,
                expected,
                found,
            } => Error::Shape {
                path: path.to_path_buf(),
                key: to_key(p),
                expected: expected.iter().copied().collect(),
                found: found.iter().copied().collect(),
            },
            ApplyError::DTypeMismatch { path: p, .. }
            | ApplyError::AdapterError { path: p, .. }
            | ApplyError::LoadError { path: p, .. } => Error::Tensor {
                path: path.to_path_buf(),
                key: to_key(p),
                reason: e.to_string(),
            },
        });
    }
    if let Some((param, _)) = result.missing.first() {
        return Err(Error::MissingKey {
            path: path.to_path_buf(),
            key: to_key(param),
            param: param.clone(),
        });
    }
    // burn-store lists a norm's `weight`/`bias` as unused even when it applied them as
    // `gamma`/`beta`; torch's `num_batches_tracked` has no counterpart.
    let applied_as = |key: &str, from: &str, to: &str| {
        key.strip_suffix(from)
            .is_some_and(|stem| result.applied.iter().any(|a| *a == format!("{stem}{to}")))
    };
    if let Some(unused) = result.unused.iter().find(|k| {
        !k.ends_with("num_batches_tracked")
            && !applied_as(k, ".weight", ".gamma")
            && !applied_as(k, ".bias", ".beta")
    }) {
        return Err(Error::UnexpectedKey {
            path: path.to_path_buf(),
            key: to_key(unused),
        });
    }
    check_finite(&model, path, to_key)?;
    Ok(model)
}

/// Reads every record of the zip archive at `path` to its end, which checks it against the
/// CRC-32 of its header.
///
/// # Errors
/// [`Error::CheckpointFormat`] naming the record that fails (or the archive, when it is not
/// a zip); [`semgraph::Error::Io`] when the file cannot be opened.
fn check_archive(path: &Path) -> Result<()> {
    let format_error = |reason: String| Error::CheckpointFormat {
        path: path.to_path_buf(),
        reason,
    };
    let file = std::fs::File::open(path).map_err(|source| Error::io(path.to_path_buf(), source))?;
    let mut archive = zip::ZipArchive::new(std::io::BufReader::new(file))
        .map_err(|e| format_error(format!("not a zip archive: {e}")))?;
    for i in 0..archive.len() {
        let mut record = archive
            .by_index(i)
            .map_err(|e| format_error(format!("record {i}: {e}")))?;
        let name = record.name().to_string();
        std::io::copy(&mut record, &mut std::io::sink()).map_err(|e| {
            format_error(format!(
                "record `{name}` is damaged (it fails its CRC-32 or cannot be read): {e}"
            ))
        })?;
    }
    Ok(())
}

/// Checks that every float tensor of `model` (parameters and batch-norm statistics) is
/// finite; `key` names a parameter path as the file names it.
///
/// # Errors
/// [`Error::Tensor`] naming the file and the first tensor holding a NaN or an infinity.
fn check_finite<B: Backend>(
    model: &Model<B>,
    path: &Path,
    key: impl Fn(&str) -> String,
) -> Result<()> {
    for tensor in model.collect(None, None, false) {
        let data = tensor.to_data().map_err(|e| Error::Tensor {
            path: path.to_path_buf(),
            key: key(&tensor.full_path()),
            reason: format!("{e:?}"),
        })?;
        let finite = match data.convert::<f32>().as_slice::<f32>() {
            Ok(values) => values.iter().all(|v| v.is_finite()),
            Err(_) => true, // not a float tensor
        };
        if !finite {
            return Err(Error::Tensor {
                path: path.to_path_buf(),
                key: key(&tensor.full_path()),
                reason: "holds a value that is not finite (NaN or infinite)".into(),
            });
        }
    }
    Ok(())
}

/// The record and config file names of a model saved under `stem`.
pub fn record_paths(stem: &Path) -> (PathBuf, PathBuf) {
    (stem.with_extension("mpk"), stem.with_extension("json"))
}

/// A burn record as named MessagePack bytes (full precision), the content of a `.mpk` file;
/// `path` names the file in errors.
pub(crate) fn record_to_bytes<B: Backend, R: Record<B>>(record: R, path: &Path) -> Result<Vec<u8>> {
    Recorder::<B>::record(
        &NamedMpkBytesRecorder::<FullPrecisionSettings>::new(),
        record,
        (),
    )
    .map_err(|e| Error::Record {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })
}

/// Writes a burn record to `path` atomically (temporary file, then rename).
///
/// # Errors
/// [`Error::Record`] or [`Error::Graph`] (I/O) naming the file.
pub(crate) fn write_record<B: Backend, R: Record<B>>(record: R, path: &Path) -> Result<()> {
    let bytes = record_to_bytes::<B, R>(record, path)?;
    Ok(semgraph::write_atomic(path, &bytes)?)
}

/// Reads a burn record written by [`write_record`].
///
/// # Errors
/// [`semgraph::Error::Io`] when the file cannot be read, [`Error::Record`] when it holds no record
/// of this type.
pub(crate) fn read_record<B: Backend, R: Record<B>>(path: &Path, device: &B::Device) -> Result<R> {
    let bytes = std::fs::read(path).map_err(|source| Error::io(path.to_path_buf(), source))?;
    let record_error = |reason: String| Error::Record {
        path: path.to_path_buf(),
        reason,
    };
    // burn's record reader panics on some malformed records (a damaged parameter id): turn
    // that into an error naming the file too.
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        Recorder::<B>::load(
            &NamedMpkBytesRecorder::<FullPrecisionSettings>::new(),
            bytes,
            device,
        )
    }))
    .map_err(|_| record_error("the record reader failed on a malformed record".into()))?
    .map_err(|e| record_error(e.to_string()))
}

/// Saves `model` in the project's format: a burn named MessagePack record (full precision)
/// at `stem.mpk` and its configuration at `stem.json`, each written atomically. Returns the
/// record's path.
///
/// # Errors
/// [`Error::Record`] or [`Error::Graph`] (I/O) naming the file that could not be written.
pub fn save<B: Backend>(model: &Model<B>, config: &ModelConfig, stem: &Path) -> Result<PathBuf> {
    let (record, json) = record_paths(stem);
    write_record::<B, _>(model.clone().into_record(), &record)?;
    semgraph::write_atomic(&json, config.to_string().as_bytes())?;
    Ok(record)
}

/// Parses a model configuration (the JSON of `stem.json`, or an ablation's `--model` file)
/// and checks it ([`ModelConfig::check`]); `path` names the file in errors.
///
/// # Errors
/// [`Error::Json`] naming the file: malformed JSON, or a setting out of range.
pub fn config_from_json_str(path: &Path, text: &str) -> Result<ModelConfig> {
    let json_error = |reason: String| Error::Json {
        path: path.to_path_buf(),
        reason,
    };
    let config: ModelConfig = serde_json::from_str(text).map_err(|e| json_error(e.to_string()))?;
    config.check().map_err(|e| json_error(e.to_string()))?;
    Ok(config)
}

/// Reads the model configuration saved beside a record (`stem.json`).
///
/// # Errors
/// [`semgraph::Error::Io`] / [`Error::Json`] naming the file (see [`config_from_json_str`]).
pub fn load_config(stem: &Path) -> Result<ModelConfig> {
    let (_, json) = record_paths(stem);
    let text = std::fs::read_to_string(&json).map_err(|source| Error::io(json.clone(), source))?;
    config_from_json_str(&json, &text)
}

/// Loads a model saved by [`save`] from `stem.mpk` and `stem.json`.
///
/// # Errors
/// [`semgraph::Error::Io`] / [`Error::Json`] for the config, [`semgraph::Error::Io`] /
/// [`Error::Record`] for the record, [`Error::Tensor`] naming a parameter whose values are not all
/// finite.
pub fn load<B: Backend>(stem: &Path, device: &B::Device) -> Result<(Model<B>, ModelConfig)> {
    let config = load_config(stem)?;
    let (record, _) = record_paths(stem);
    let model = config
        .init::<B>(device)
        .load_record(read_record::<B, _>(&record, device)?);
    check_finite(&model, &record, str::to_string)?;
    Ok((model, config))
}

/// Every float tensor of `model`'s record (parameters and batch-norm statistics) as values,
/// in module order: what two trained models are compared by.
///
/// # Errors
/// [`Error::Input`] when a tensor cannot be read back as `f32`.
pub fn tensor_values<B: Backend>(model: &Model<B>) -> Result<Vec<Vec<f32>>> {
    struct Collect(Vec<TensorData>);
    impl<B: Backend> ModuleVisitor<B> for Collect {
        fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<B, D>>) {
            self.0.push(param.val().into_data());
        }
    }
    let mut collect = Collect(Vec::new());
    model.visit(&mut collect);
    collect
        .0
        .into_iter()
        .map(|data| {
            data.convert::<f32>()
                .to_vec::<f32>()
                .map_err(|e| Error::Input(format!("a model tensor: {e:?}")))
        })
        .collect()
}

/// Number of scalars in the model's record (parameters and batch-norm statistics).
pub fn parameter_count<B: Backend>(model: &Model<B>) -> usize {
    model.num_params()
}
