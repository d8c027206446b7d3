//! The loss: binary cross-entropy on the sigmoid score (the released trainer's `nn.BCELoss`).

use burn::prelude::*;

/// Binary cross-entropy of probabilities `p` against 0/1 `targets`, clamped away from 0 and 1.
///
/// # Shapes
/// - p, targets: `[batch]`
/// - output: `[1]`
pub fn binary_cross_entropy<B: Backend>(p: Tensor<B, 1>, targets: Tensor<B, 1>) -> Tensor<B, 1> {
    let p = p.clamp(1e-7, 1.0 - 1e-7);
    let ones = targets.ones_like();
    let loss = targets.clone() * p.clone().log() + (ones.clone() - targets) * (ones - p).log();
    loss.mean().neg()
}
