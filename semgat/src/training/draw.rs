//! Drawing pairs into model inputs: each time a pair is drawn, both graphs are subsampled
//! anew to the model's node count (uniformly without replacement, ascending order kept, zero
//! padding; see [`ModelInput::from_graph`]) and augmented.

use super::augment::augment_pair;
use super::pairs::GraphPairs;
use super::seeds::{Stream, derive};
use crate::Result;
use crate::data::GraphBatch;
use crate::encoder::EncoderConfig;
use burn::prelude::*;
use rand::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use semgraph::ModelInput;

/// The inputs of pair `pair` of `set` as drawn in epoch `epoch` (from 0) of a run seeded with
/// `seed`: a function of those alone, so a resumed run draws what an uninterrupted one does.
pub fn draw_pair(
    set: &GraphPairs,
    pair: usize,
    encoder: &EncoderConfig,
    seed: u64,
    epoch: usize,
    augment: bool,
) -> (ModelInput, ModelInput) {
    let mut rng = ChaCha8Rng::seed_from_u64(derive(seed, Stream::Draw, epoch as u64, pair as u64));
    let p = set.pairs()[pair];
    let layout = encoder.input_config();
    let graphs = set.graphs();
    let mut first = ModelInput::from_graph(&graphs[p.first], &layout, rng.next_u64());
    let mut second = ModelInput::from_graph(&graphs[p.second], &layout, rng.next_u64());
    if augment {
        augment_pair(&mut first, &mut second, &mut rng);
    }
    (first, second)
}

/// The input of graph `graph` of a validation set: subsampled with a seed of the run and the
/// graph, the same in every epoch, and never augmented.
pub(crate) fn validation_input(
    set: &GraphPairs,
    graph: usize,
    encoder: &EncoderConfig,
    seed: u64,
) -> ModelInput {
    let seed = derive(seed, Stream::Validation, graph as u64, 0);
    ModelInput::from_graph(&set.graphs()[graph], &encoder.input_config(), seed)
}

/// One optimiser step's batch: both sides of the pairs and their 0/1 targets.
pub(crate) struct DrawnBatch<B: Backend> {
    /// The first graphs.
    pub first: GraphBatch<B>,
    /// The second graphs.
    pub second: GraphBatch<B>,
    /// `[batch]`: 1 for a revisit, 0 otherwise.
    pub targets: Tensor<B, 1>,
}

/// Draws the pairs `chunk` of `set` (see [`draw_pair`]) into one batch.
///
/// # Errors
/// [`crate::Error::Input`] when the graphs do not fit the model (e.g. no FPFH descriptors
/// for an FPFH model).
pub(crate) fn draw_batch<B: Backend>(
    set: &GraphPairs,
    chunk: &[usize],
    encoder: &EncoderConfig,
    (seed, epoch, augment): (u64, usize, bool),
    device: &B::Device,
) -> Result<DrawnBatch<B>> {
    let (first, second): (Vec<ModelInput>, Vec<ModelInput>) = chunk
        .iter()
        .map(|&i| draw_pair(set, i, encoder, seed, epoch, augment))
        .unzip();
    let targets: Vec<f32> = chunk
        .iter()
        .map(|&i| f32::from(u8::from(set.pairs()[i].positive)))
        .collect();
    let (first, second): (Vec<&ModelInput>, Vec<&ModelInput>) =
        (first.iter().collect(), second.iter().collect());
    Ok(DrawnBatch {
        first: GraphBatch::new(&first, encoder.geometry, device)?,
        second: GraphBatch::new(&second, encoder.geometry, device)?,
        targets: Tensor::from_data(TensorData::new(targets, [chunk.len()]), device),
    })
}
