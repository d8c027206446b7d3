//! Inference: encoding graphs once, comparing cached vectors, scoring pair files.

use crate::checkpoint;
use crate::comparator::Comparator;
use crate::data::GraphBatch;
use crate::encoder::Encoder;
use crate::host::to_host;
use crate::model::{Model, ModelConfig, ModelKind};
use crate::{BackendJob, Device, Error, Result};
use burn::prelude::*;
use semgraph::graph_file::GraphFile;
use semgraph::{InputConfig, ModelInput};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The CPU backend used where a caller names none (burn-ndarray, f32).
pub type CpuBackend = burn_ndarray::NdArray<f32>;

/// The GPU backend (burn-wgpu, f32), with the `wgpu` feature.
#[cfg(feature = "wgpu")]
pub type GpuBackend = burn_wgpu::Wgpu<f32, i32>;

/// Rows of a `[rows, cols]` tensor as vectors.
///
/// # Errors
/// As [`values`].
pub(crate) fn rows<B: Backend>(t: Tensor<B, 2>) -> Result<Vec<Vec<f32>>> {
    let [_, cols] = t.dims();
    let data = to_host(t)?;
    Ok(data.chunks(cols.max(1)).map(<[f32]>::to_vec).collect())
}

impl<B: crate::FusedBackend> Encoder<B> {
    /// Encodes graphs into graph vectors, `batch_size` graphs per forward pass.
    ///
    /// # Errors
    /// [`Error::Input`] when inputs do not fit the model (see [`GraphBatch::new`]);
    /// [`Error::TensorRead`] when the vectors cannot be read back.
    pub fn encode(
        &self,
        inputs: &[ModelInput],
        config: &crate::EncoderConfig,
        batch_size: usize,
        device: &B::Device,
    ) -> Result<Vec<Vec<f32>>> {
        let mut out = Vec::with_capacity(inputs.len());
        for chunk in inputs.chunks(batch_size.max(1)) {
            let refs: Vec<&ModelInput> = chunk.iter().collect();
            let batch = GraphBatch::new(&refs, config.geometry, device)?;
            out.extend(rows(self.forward(&batch))?);
        }
        Ok(out)
    }
}

impl<B: Backend> Comparator<B> {
    /// Scores cached graph vectors pairwise, `e1[i]` against `e2[i]`.
    ///
    /// # Errors
    /// [`Error::Input`] when the lists differ in length or a vector has the wrong size;
    /// [`Error::TensorRead`] when the scores cannot be read back.
    pub fn compare(
        &self,
        e1: &[Vec<f32>],
        e2: &[Vec<f32>],
        device: &B::Device,
    ) -> Result<Vec<f32>> {
        if e1.len() != e2.len() {
            return Err(Error::Input(format!(
                "{} vs {} vectors",
                e1.len(),
                e2.len()
            )));
        }
        if e1.is_empty() {
            return Ok(Vec::new());
        }
        let a = self.stack(e1, device)?;
        let b = self.stack(e2, device)?;
        to_host(self.forward(a, b))
    }

    /// Vectors as a `[n, V]` tensor.
    ///
    /// # Errors
    /// [`Error::Input`] when a vector is not of the comparator's size.
    pub fn stack(&self, vectors: &[Vec<f32>], device: &B::Device) -> Result<Tensor<B, 2>> {
        let v = self.weight_matrix.dims()[0];
        if let Some(bad) = vectors.iter().find(|e| e.len() != v) {
            return Err(Error::Input(format!(
                "a {}-d vector for a {v}-d comparator",
                bad.len()
            )));
        }
        let flat: Vec<f32> = vectors.iter().flatten().copied().collect();
        Ok(Tensor::from_data(
            TensorData::new(flat, [vectors.len(), v]),
            device,
        ))
    }
}

/// Scores and graph vectors of a list of pairs, in pair order.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PairScores {
    /// Similarity per pair, in (0, 1).
    pub scores: Vec<f32>,
    /// Graph vector of each pair's first graph.
    pub graph_vectors_1: Vec<Vec<f32>>,
    /// Graph vector of each pair's second graph.
    pub graph_vectors_2: Vec<Vec<f32>>,
}

/// Scores pairs of model inputs, `batch_size` pairs per forward pass.
///
/// # Errors
/// [`Error::Input`] when inputs do not fit the model; [`Error::TensorRead`] when the results
/// cannot be read back.
pub fn score_pairs<B: crate::FusedBackend>(
    model: &Model<B>,
    config: &ModelConfig,
    pairs: &[(ModelInput, ModelInput)],
    batch_size: usize,
    device: &B::Device,
) -> Result<PairScores> {
    let kernels = crate::Kernels::auto::<B>(device);
    score_pairs_with(model, config, pairs, batch_size, kernels, device)
}

/// [`score_pairs`] on the encoder kernels `kernels`.
///
/// # Errors
/// As [`score_pairs`].
pub fn score_pairs_with<B: crate::FusedBackend>(
    model: &Model<B>,
    config: &ModelConfig,
    pairs: &[(ModelInput, ModelInput)],
    batch_size: usize,
    kernels: crate::Kernels,
    device: &B::Device,
) -> Result<PairScores> {
    let mut out = PairScores::default();
    for chunk in pairs.chunks(batch_size.max(1)) {
        let first: Vec<&ModelInput> = chunk.iter().map(|p| &p.0).collect();
        let second: Vec<&ModelInput> = chunk.iter().map(|p| &p.1).collect();
        let g1 = GraphBatch::new(&first, config.encoder.geometry, device)?;
        let g2 = GraphBatch::new(&second, config.encoder.geometry, device)?;
        let (scores, e1, e2) = model.forward_with(&g1, &g2, kernels, None);
        out.scores.extend(to_host(scores)?);
        out.graph_vectors_1.extend(rows(e1)?);
        out.graph_vectors_2.extend(rows(e2)?);
    }
    Ok(out)
}

/// One pair of a pairs file (the format of `shared/reference/vectors/*.json`).
#[derive(Clone, Debug, Deserialize)]
pub struct PairRecord {
    /// The first graph.
    pub graph_1: GraphFile,
    /// The second graph.
    pub graph_2: GraphFile,
}

/// A pairs file: `{"pairs": [{"graph_1": {...}, "graph_2": {...}}, ...]}`.
#[derive(Clone, Debug, Deserialize)]
pub struct PairsFile {
    /// The pairs, in order.
    pub pairs: Vec<PairRecord>,
}

/// Reads a pairs file and lays its graphs out as model inputs (graphs larger than the
/// input are sampled with seed 0).
///
/// # Errors
/// [`semgraph::Error::Io`] / [`Error::Json`] naming the file, or the graph's own error (a node
/// class beyond the layout's naming the file and the pair).
pub fn read_pairs(path: &Path, input: &InputConfig) -> Result<Vec<(ModelInput, ModelInput)>> {
    let text =
        std::fs::read_to_string(path).map_err(|source| Error::io(path.to_path_buf(), source))?;
    let file: PairsFile = serde_json::from_str(&text).map_err(|e| Error::Json {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })?;
    file.pairs
        .into_iter()
        .enumerate()
        .map(|(k, p)| {
            let g1 = p.graph_1.into_graph(path)?;
            let g2 = p.graph_2.into_graph(path)?;
            let source = |n: usize| format!("{}: pair {k}, graph_{n}", path.display());
            input.check_graph(&g1, &source(1))?;
            input.check_graph(&g2, &source(2))?;
            Ok((
                ModelInput::from_graph(&g1, input, 0),
                ModelInput::from_graph(&g2, input, 0),
            ))
        })
        .collect()
}

/// Loads a checkpoint: a released PyTorch file (`.pth`, `.pt`) of the published model
/// `kind`, or the project's own record (`stem.mpk` beside `stem.json`).
///
/// # Errors
/// The errors of [`checkpoint::load_pytorch`] and [`checkpoint::load`].
pub fn load_checkpoint<B: Backend>(
    kind: ModelKind,
    path: &Path,
    device: &B::Device,
) -> Result<(Model<B>, ModelConfig)> {
    match path.extension().and_then(|e| e.to_str()) {
        Some("pth" | "pt") => {
            let config = ModelConfig::of(kind);
            Ok((
                checkpoint::load_pytorch(kind, path, &config, device)?,
                config,
            ))
        }
        _ => checkpoint::load(path, device),
    }
}

/// `cargo xtask score`: scores every pair of `pairs` with the checkpoint on `device` and
/// writes `{"scores": [...], "graph_vectors_1": [[...]], "graph_vectors_2": [[...]]}` to `out`
/// (atomically), in pair order.
///
/// # Errors
/// Any error reading the checkpoint or the pairs, or writing `out`; [`Error::Device`] when
/// `device` cannot run.
pub fn score_pairs_file(
    kind: ModelKind,
    checkpoint: &Path,
    pairs: &Path,
    out: &Path,
    device: Device,
) -> Result<PairScores> {
    struct Job<'a> {
        kind: ModelKind,
        checkpoint: &'a Path,
        pairs: &'a Path,
    }
    impl BackendJob for Job<'_> {
        type Output = Result<PairScores>;
        fn run<B: crate::FusedBackend>(self, device: &B::Device) -> Result<PairScores> {
            let (model, config) = load_checkpoint::<B>(self.kind, self.checkpoint, device)?;
            let inputs = read_pairs(self.pairs, &config.encoder.input_config())?;
            score_pairs(&model, &config, &inputs, 64, device)
        }
    }
    let scores = device.run(Job {
        kind,
        checkpoint,
        pairs,
    })??;
    let json = serde_json::to_string(&scores).map_err(|e| Error::Json {
        path: out.to_path_buf(),
        reason: e.to_string(),
    })?;
    semgraph::write_atomic(out, json.as_bytes())?;
    Ok(scores)
}
