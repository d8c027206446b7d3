//! The encoder as the kernels see it: its parameters as one flat vector and, per layer,
//! where its own parameters lie in that vector ([`crate::encoder_plan`] lays a model out).

use super::gat::GatShape;
use crate::edge_order::EdgeOrder;

/// A parameter's place in the flat vector.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Slot {
    /// Its first value's index.
    pub start: usize,
    /// Its number of values.
    pub len: usize,
}

impl Slot {
    /// The parameter's values.
    pub(crate) fn of<'a>(&self, params: &'a [f32]) -> &'a [f32] {
        &params[self.start..self.start + self.len]
    }

    /// Adds `grad` to the parameter's gradient.
    pub(crate) fn add(&self, grads: &mut [f32], grad: &[f32]) {
        for (g, v) in grads[self.start..self.start + self.len]
            .iter_mut()
            .zip(grad)
        {
            *g += v;
        }
    }
}

/// A batch norm: its affine parameters and settings, and its place among the encoder's norms.
#[derive(Clone, Copy, Debug)]
pub(crate) struct NormPlan {
    pub gamma: Slot,
    pub beta: Slot,
    pub epsilon: f64,
    /// Index into the encoder's norms (running statistics, updates).
    pub index: usize,
}

/// A graph convolution.
#[derive(Clone, Copy, Debug)]
pub(crate) enum ConvPlan {
    /// `weights` `[2F, F']`, `a` `[c, H]`.
    Gat {
        weights: Slot,
        a: Slot,
        shape: GatShape,
    },
    /// `weight` `[F', 2F, 1, 1]` (torch layout).
    Edge { weight: Slot },
}

/// One graph layer.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LayerPlan {
    pub conv: ConvPlan,
    pub d_in: usize,
    pub d_out: usize,
    pub norm: NormPlan,
}

/// Which input a branch reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Input {
    Geometry,
    Centroid,
    OneHot,
}

/// A branch: its input and its layers.
#[derive(Clone, Debug)]
pub(crate) struct BranchPlan {
    pub input: Input,
    /// The branch's number in dropout sites (geometry 0, centroid 1, semantic 2).
    pub site: usize,
    pub layers: Vec<LayerPlan>,
    /// Neighbours per node.
    pub k: usize,
    /// The order of the edge feature's halves.
    pub order: EdgeOrder,
}

/// A self-attention.
#[derive(Clone, Copy, Debug)]
pub(crate) struct AttentionPlan {
    pub in_w: Slot,
    pub in_b: Slot,
    pub out_w: Slot,
    pub out_b: Slot,
    pub e: usize,
    pub heads: usize,
}

/// The fusion of the branches.
#[derive(Clone, Copy, Debug)]
pub(crate) enum FusionPlan {
    /// Self-attention, then average pooling of the features with window `window`.
    Attention {
        attention: AttentionPlan,
        window: usize,
    },
    /// 1x1 convolution `weight` (`[d_model, d_in, 1]`), batch norm, LeakyReLU.
    Conv {
        weight: Slot,
        d_in: usize,
        norm: NormPlan,
    },
}

/// The graph embedding.
#[derive(Clone, Copy, Debug)]
pub(crate) enum PoolingPlan {
    Attention(AttentionPlan),
    SimGnn { weight: Slot },
}

/// The whole encoder.
#[derive(Clone, Debug)]
pub(crate) struct Plan {
    pub branches: Vec<BranchPlan>,
    pub fusion: FusionPlan,
    pub pooling: PoolingPlan,
    /// Features per node after the fusion (the graph vector's size).
    pub d_model: usize,
    /// Values in the flat parameter vector.
    pub len: usize,
    /// Number of batch norms.
    pub norms: usize,
}
