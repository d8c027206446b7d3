//! The backends the networks run on: burn's `Backend` plus what the fused encoder needs to
//! know of it, which is whether it can record the fused kernels as one autodiff operation.
//!
//! Inference runs the fused kernels on any backend. Training runs them on `Autodiff<X>`,
//! which records them as one custom operation ([`super::autodiff`]); on a backend that
//! takes the trait's defaults, training falls back to burn tensor ops
//! ([`crate::Kernels::TensorOps`]).

use super::autodiff;
use crate::Result;
use crate::dropout::Dropout;
use crate::kernels::pass::{HostInput, RunningStats};
use crate::kernels::plan::Plan;
use burn::backend::Autodiff;
use burn::prelude::*;
use burn::tensor::backend::AutodiffBackend;

/// A burn backend the networks run on. [`crate::CpuBackend`], `GpuBackend` (the `wgpu`
/// feature) and `Autodiff` over any of them implement it; another burn backend opts in with
/// `impl semgat::FusedBackend for MyBackend {}`, which trains with burn tensor ops.
pub trait FusedBackend: Backend {
    /// The operation that records the fused encoder in this backend's autodiff graph, where
    /// training on it can; `None` (the default): training runs the encoder as burn tensor
    /// ops.
    #[doc(hidden)]
    fn fused_recorder() -> Option<FusedRecorder<Self>> {
        None
    }
}

/// Encodes a [`RecordedCall`] from the flat parameters, recorded in the backend's autodiff
/// graph ([`FusedBackend::fused_recorder`]).
#[doc(hidden)]
pub type FusedRecorder<B> = fn(Tensor<B, 1>, RecordedCall<'_>) -> Recorded<B>;

/// A backend the networks train on: burn's autodiff backend over a [`FusedBackend`]
/// (validation runs on the inner backend).
pub trait FusedAutodiffBackend: AutodiffBackend<InnerBackend: FusedBackend> + FusedBackend {}

impl<B> FusedAutodiffBackend for B where
    B: AutodiffBackend<InnerBackend: FusedBackend> + FusedBackend
{
}

/// What a [`FusedRecorder`] encodes: the encoder's layout, the batch on the
/// host and its dropout.
#[doc(hidden)]
pub struct RecordedCall<'a> {
    pub(super) plan: Plan,
    pub(super) input: &'a HostInput,
    pub(super) dropout: Option<Dropout>,
}

/// What a [`FusedRecorder`] returns: the graph vectors, recorded, and the batch
/// norms' batch statistics (or why the batch could not be read).
#[doc(hidden)]
pub struct Recorded<B: Backend>(pub(super) Result<(Tensor<B, 2>, Vec<RunningStats>)>);

impl FusedBackend for crate::CpuBackend {}

#[cfg(feature = "wgpu")]
impl FusedBackend for crate::GpuBackend {}

impl<X: FusedBackend> FusedBackend for Autodiff<X> {
    fn fused_recorder() -> Option<FusedRecorder<Self>> {
        Some(|flat, call| Recorded(autodiff::encode(flat, call)))
    }
}
