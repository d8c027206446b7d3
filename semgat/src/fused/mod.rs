//! The encoder on the fused kernels ([`crate::kernels`]), as burn sees it: the batch read to
//! the host, the parameters flattened, the vectors handed back, and in training one custom
//! autodiff operation (see [`autodiff`]) on the backends that record it ([`FusedBackend`]);
//! in inference (a backend without autodiff) the kernels run directly.

mod autodiff;
mod backend;

use crate::Result;
use crate::data::GraphBatch;
use crate::dropout::Dropout;
use crate::host::to_host;
use crate::kernels::pass::{self, Dims, HostInput, RunningStats, Stats};
use crate::kernels::plan::Plan;
use burn::nn::BatchNorm;
use burn::prelude::*;

pub use backend::{FusedAutodiffBackend, FusedBackend, Recorded, RecordedCall};

/// The encoder's parameters in plan order, and its batch norms in norm order.
pub(crate) struct Parts<'a, B: Backend> {
    /// Each parameter, flattened.
    pub params: Vec<Tensor<B, 1>>,
    /// The batch norms.
    pub norms: Vec<&'a BatchNorm<B>>,
}

/// The graph vectors of `input` on the fused kernels for an encoder laid out as `plan` and
/// `parts` ([`crate::encoder_plan`]), differentiable when `B` records gradients (batch
/// statistics, running statistics updated as burn's `BatchNorm` does); `None` when `B`
/// records gradients but not of the fused kernels ([`FusedBackend::fused_recorder`]).
pub(crate) fn encode<B: FusedBackend>(
    plan: Plan,
    parts: Parts<'_, B>,
    input: &GraphBatch<B>,
    dropout: Option<Dropout>,
) -> Option<Result<Tensor<B, 2>>> {
    let device = input.centroid.device();
    let recorder = match (B::ad_enabled(&device), B::fused_recorder()) {
        (false, _) => None,
        (true, Some(record)) => Some(record),
        (true, None) => return None,
    };
    Some((|| {
        let host = read_input(input)?;
        let flat = Tensor::cat(parts.params, 0);
        if let Some(record) = recorder {
            let call = RecordedCall {
                plan,
                input: &host,
                dropout,
            };
            let Recorded(recorded) = record(flat, call);
            let (vectors, stats) = recorded?;
            for (norm, stats) in parts.norms.iter().zip(stats) {
                update_running(norm, stats, &device);
            }
            return Ok(vectors);
        }
        let params = to_host(flat)?;
        let running = parts
            .norms
            .iter()
            .map(|norm| {
                Ok(RunningStats {
                    mean: to_host(norm.running_mean.value())?,
                    var: to_host(norm.running_var.value())?,
                })
            })
            .collect::<Result<Vec<_>>>()?;
        let vectors = match dropout {
            None => pass::infer(&plan, &params, &host, &running)?,
            // Masks are drawn over the whole batch.
            Some(_) => {
                pass::forward(&plan, &params, &host, &Stats::Running(&running), dropout)?.vectors
            }
        };
        let shape = [host.dims.graphs, plan.d_model];
        Ok(Tensor::from_data(TensorData::new(vectors, shape), &device))
    })())
}

/// The inputs of a batch on the host.
fn read_input<B: Backend>(input: &GraphBatch<B>) -> Result<HostInput> {
    let [graphs, nodes, centroid] = input.centroid.dims();
    let read =
        |t: &Tensor<B, 3>| -> Result<(Vec<f32>, usize)> { Ok((to_host(t.clone())?, t.dims()[2])) };
    let one_hot = read(&input.one_hot)?;
    let geometry = input.geometry.as_ref().map(read).transpose()?;
    Ok(HostInput {
        dims: Dims { graphs, nodes },
        geometry,
        centroid: (to_host(input.centroid.clone())?, centroid),
        one_hot,
    })
}

/// `running = running (1 - momentum) + batch momentum`, as burn's `BatchNorm` updates it.
fn update_running<B: Backend>(norm: &BatchNorm<B>, stats: RunningStats, device: &B::Device) {
    let update = |state: &burn::module::RunningState<Tensor<B, 1>>, batch: Vec<f32>| {
        let len = batch.len();
        let batch = Tensor::<B, 1>::from_data(TensorData::new(batch, [len]), device);
        let value = state
            .value_sync()
            .to_device(device)
            .mul_scalar(1.0 - norm.momentum)
            .add(batch.mul_scalar(norm.momentum));
        state.update(value.detach());
    };
    update(&norm.running_mean, stats.mean);
    update(&norm.running_var, stats.var);
}
