//! The full model: a shared encoder and the comparison head.

use crate::branch::Kernels;
use crate::comparator::{Comparator, ComparatorConfig};
use crate::data::GraphBatch;
use crate::encoder::{Encoder, EncoderConfig};
use burn::module::{ModuleVisitor, Param};
use burn::prelude::*;
use serde::{Deserialize, Serialize};

/// The two published models.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum ModelKind {
    /// The paper's model (SemanticLoopClosure, "SGPR_Geo_Attention_Attention_Fusion").
    Slc,
    /// The SGPR baseline (SG_PR).
    Sgpr,
}

/// Configuration of a [`Model`]; saved beside its record.
#[derive(Config, Debug)]
pub struct ModelConfig {
    /// The encoder (branches, fusion, graph embedding).
    pub encoder: EncoderConfig,
    /// The comparison head.
    pub comparator: ComparatorConfig,
}

impl ModelConfig {
    /// The paper's model.
    pub fn paper() -> Self {
        Self::new(EncoderConfig::paper(), ComparatorConfig::paper())
    }

    /// The SGPR baseline.
    pub fn sgpr() -> Self {
        Self::new(EncoderConfig::sgpr(), ComparatorConfig::sgpr())
    }

    /// The configuration of a published model.
    pub fn of(kind: ModelKind) -> Self {
        match kind {
            ModelKind::Slc => Self::paper(),
            ModelKind::Sgpr => Self::sgpr(),
        }
    }

    /// Initialises the model with random weights (from the backend's seeded generator).
    ///
    /// burn draws a parameter on its first use; here every parameter is drawn at once, in
    /// the module's order, so that a seed gives the same weights whichever kernels run first.
    pub fn init<B: Backend>(&self, device: &B::Device) -> Model<B> {
        let model = Model {
            encoder: self.encoder.init(device),
            comparator: self
                .comparator
                .clone()
                .with_vector_size(self.encoder.vector_size)
                .init(device),
        };
        model.visit(&mut DrawNow);
        model
    }
}

/// Draws every parameter it visits.
struct DrawNow;

impl<B: Backend> ModuleVisitor<B> for DrawNow {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<B, D>>) {
        param.val();
    }
}

/// Graph encoder and comparator; the encoder is shared by both graphs of a pair.
#[derive(Module, Debug)]
pub struct Model<B: Backend> {
    /// Graph to graph vector.
    pub encoder: Encoder<B>,
    /// Two graph vectors to a score.
    pub comparator: Comparator<B>,
}

impl<B: crate::FusedBackend> Model<B> {
    /// Scores pairs of graphs: both batches are encoded (as one batch) and compared row by row
    /// ([`Kernels::auto`], no dropout).
    ///
    /// # Shapes
    /// - g1, g2: batches of the same length `batch`
    /// - output: scores `[batch]`, graph vectors `[batch, V]` and `[batch, V]`
    ///
    /// # Panics
    /// When the backend cannot read a tensor back (see [`Encoder::try_forward`]).
    pub fn forward(
        &self,
        g1: &GraphBatch<B>,
        g2: &GraphBatch<B>,
    ) -> (Tensor<B, 1>, Tensor<B, 2>, Tensor<B, 2>) {
        self.forward_with(g1, g2, Kernels::auto::<B>(&g1.centroid.device()), None)
    }

    /// [`Model::forward`] in training, with the encoder's dropout drawn from `seed` (one seed
    /// per optimiser step, see [`crate::training::step_seed`]).
    ///
    /// # Panics
    /// When the backend cannot read a tensor back (see [`Encoder::try_forward`]).
    pub fn forward_dropout(
        &self,
        g1: &GraphBatch<B>,
        g2: &GraphBatch<B>,
        seed: u64,
    ) -> (Tensor<B, 1>, Tensor<B, 2>, Tensor<B, 2>) {
        self.forward_with(
            g1,
            g2,
            Kernels::auto::<B>(&g1.centroid.device()),
            Some(seed),
        )
    }

    /// [`Model::forward`] with the chosen kernels, and dropout when `dropout_seed` is given.
    ///
    /// # Panics
    /// When the backend cannot read a tensor back (see [`Encoder::try_forward`]).
    pub fn forward_with(
        &self,
        g1: &GraphBatch<B>,
        g2: &GraphBatch<B>,
        kernels: Kernels,
        dropout_seed: Option<u64>,
    ) -> (Tensor<B, 1>, Tensor<B, 2>, Tensor<B, 2>) {
        let batch = g1.len();
        let both = GraphBatch::cat(g1, g2);
        let e = self
            .encoder
            .try_forward(&both, kernels, dropout_seed)
            .unwrap_or_else(|err| panic!("model forward: {err}")); // [2 * batch, V]
        let v = e.dims()[1];
        let e1 = e.clone().slice([0..batch, 0..v]);
        let e2 = e.slice([batch..2 * batch, 0..v]);
        (self.comparator.forward(e1.clone(), e2.clone()), e1, e2)
    }
}
