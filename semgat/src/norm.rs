//! Batch normalisation of rows of channels.

use burn::nn::BatchNorm;
use burn::prelude::*;

/// Normalises `x` (`[rows, channels]`, each row one sample) with `norm`: batch statistics
/// when the backend records gradients, running statistics (as one fused affine map) otherwise.
///
/// # Shapes
/// - x: `[rows, channels]`
/// - output: `[rows, channels]`
pub(crate) fn batch_norm_rows<B: Backend>(norm: &BatchNorm<B>, x: Tensor<B, 2>) -> Tensor<B, 2> {
    if B::ad_enabled(&x.device()) {
        return norm.forward(x);
    }
    let scale = norm.gamma.val() / (norm.running_var.value().add_scalar(norm.epsilon)).sqrt();
    let shift = norm.beta.val() - norm.running_mean.value() * scale.clone();
    x * scale.unsqueeze_dim(0) + shift.unsqueeze_dim(0)
}
