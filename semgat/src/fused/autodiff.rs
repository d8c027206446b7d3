//! The fused encoder as one custom operation of burn's autodiff: the forward pass runs the
//! host kernels on the flat parameter vector and keeps the batch's activations, the backward
//! pass turns the gradient at the graph vectors into the gradient at that vector, from which
//! burn's own graph takes each parameter's share. Optimisers and records see ordinary
//! parameters.
//!
//! The operation is generic over the inner backend (data makes a round trip through the
//! host); [`super::FusedBackend`] registers it for `Autodiff<X>`.

use super::backend::RecordedCall;
use crate::Result;
use crate::host::to_host;
use crate::kernels::pass::{self, Forward, RunningStats, Stats};
use crate::kernels::plan::Plan;
use burn::backend::Autodiff;
use burn::backend::autodiff::checkpoint::base::Checkpointer;
use burn::backend::autodiff::checkpoint::strategy::NoCheckpointing;
use burn::backend::autodiff::grads::Gradients;
use burn::backend::autodiff::ops::{Backward, Ops, OpsKind};
use burn::prelude::*;
use burn::tensor::TensorPrimitive;
use std::sync::Arc;

/// What the backward pass needs: the plan, the parameters and the batch's activations.
struct Saved {
    plan: Plan,
    params: Vec<f32>,
    tape: pass::Tape,
}

impl std::fmt::Debug for Saved {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Saved")
            .field("params", &self.params.len())
            .finish_non_exhaustive()
    }
}

/// The backward step of the fused encoder.
#[derive(Debug)]
struct EncoderBackward;

impl<X: Backend> Backward<X, 1> for EncoderBackward {
    type State = Arc<Saved>;

    fn backward(self, ops: Ops<Self::State, 1>, grads: &mut Gradients, _: &mut Checkpointer) {
        let [parent] = ops.parents;
        let grad = grads.consume::<X>(&ops.node);
        let Some(parent) = parent else {
            return;
        };
        let grad = Tensor::<X, 2>::from_primitive(TensorPrimitive::Float(grad));
        let device = grad.device();
        // A backward step cannot return an error: a failed read of the gradient is fatal.
        let grad = to_host(grad).unwrap_or_else(|e| panic!("fused encoder backward: {e}"));
        let saved = &ops.state;
        let g_params = pass::backward(&saved.plan, &saved.params, &saved.tape, &grad);
        let len = g_params.len();
        let g = Tensor::<X, 1>::from_data(TensorData::new(g_params, [len]), &device);
        grads.register::<X>(parent.id, g.into_primitive().tensor());
    }
}

/// The graph vectors of `call` from the flat parameters `flat`, recorded in `Autodiff<X>`'s
/// graph as one operation, and the batch norms' batch statistics.
pub(super) fn encode<X: Backend>(
    flat: Tensor<Autodiff<X>, 1>,
    call: RecordedCall<'_>,
) -> Result<(Tensor<Autodiff<X>, 2>, Vec<RunningStats>)> {
    let RecordedCall {
        plan,
        input,
        dropout,
    } = call;
    let flat = flat.into_primitive().tensor();
    let inner = Tensor::<X, 1>::from_primitive(TensorPrimitive::Float(flat.primitive.clone()));
    let device = inner.device();
    let params = to_host(inner)?;
    let Forward {
        vectors,
        batch_stats,
        tape,
    } = pass::forward(&plan, &params, input, &Stats::Batch, dropout)?;
    let shape = [input.dims.graphs, plan.d_model];
    let out = Tensor::<X, 2>::from_data(TensorData::new(vectors, shape), &device)
        .into_primitive()
        .tensor();
    let out = match <EncoderBackward as Backward<X, 1>>::prepare::<NoCheckpointing>(
        EncoderBackward,
        [flat.node.clone()],
    )
    .compute_bound()
    .stateful()
    {
        OpsKind::Tracked(prep) => prep.finish(Arc::new(Saved { plan, params, tape }), out),
        OpsKind::UnTracked(prep) => prep.finish(out),
    };
    Ok((
        Tensor::from_primitive(TensorPrimitive::Float(out)),
        batch_stats,
    ))
}
