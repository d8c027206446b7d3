//! The encoder as the fused kernels see it: its parameters as one flat vector and, per
//! layer, where its own parameters lie in that vector.

use super::gat::GatShape;
use crate::edge_order::EdgeOrder;
use crate::encoder::Encoder;
use crate::{Branch, SelfAttention};
use burn::module::Param;
use burn::nn::BatchNorm;
use burn::prelude::*;

/// A parameter's place in the flat vector.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Slot {
    start: usize,
    len: usize,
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

/// The encoder's parameters in plan order, and its batch norms in norm order.
pub(crate) struct Parts<'a, B: Backend> {
    /// Each parameter, flattened.
    pub params: Vec<Tensor<B, 1>>,
    /// The batch norms.
    pub norms: Vec<&'a BatchNorm<B>>,
}

/// Collects parameters into the flat layout.
struct Builder<'a, B: Backend> {
    parts: Parts<'a, B>,
    len: usize,
}

impl<'a, B: Backend> Builder<'a, B> {
    fn push<const D: usize>(&mut self, param: &Param<Tensor<B, D>>) -> Slot {
        let len = param.shape().num_elements();
        let slot = Slot {
            start: self.len,
            len,
        };
        self.parts.params.push(param.val().reshape([len]));
        self.len += len;
        slot
    }

    fn norm(&mut self, norm: &'a BatchNorm<B>) -> NormPlan {
        let plan = NormPlan {
            gamma: self.push(&norm.gamma),
            beta: self.push(&norm.beta),
            epsilon: norm.epsilon,
            index: self.parts.norms.len(),
        };
        self.parts.norms.push(norm);
        plan
    }

    fn branch(&mut self, branch: &'a Branch<B>, input: Input, site: usize) -> Option<BranchPlan> {
        if branch.k > usize::from(u16::MAX) {
            return None;
        }
        let layers = branch
            .layers
            .iter()
            .map(|layer| {
                let (conv, d_in, d_out) = match (&layer.gat, &layer.edge) {
                    (Some(gat), _) => {
                        let [two_d_in, d_out] = gat.weights.dims();
                        let [channels, heads] = gat.a.dims();
                        let conv = ConvPlan::Gat {
                            weights: self.push(&gat.weights),
                            a: self.push(&gat.a),
                            shape: GatShape {
                                d_in: two_d_in / 2,
                                heads,
                                channels,
                            },
                        };
                        (heads * channels == d_out).then_some((conv, two_d_in / 2, d_out))?
                    }
                    (None, Some(edge)) => {
                        let [d_out, two_d_in, _, _] = edge.weight.dims();
                        let conv = ConvPlan::Edge {
                            weight: self.push(&edge.weight),
                        };
                        (conv, two_d_in / 2, d_out)
                    }
                    (None, None) => return None,
                };
                Some(LayerPlan {
                    conv,
                    d_in,
                    d_out,
                    norm: self.norm(&layer.norm),
                })
            })
            .collect::<Option<Vec<_>>>()?;
        Some(BranchPlan {
            input,
            site,
            layers,
            k: branch.k,
            order: branch.edge_order,
        })
    }

    fn attention(&mut self, attention: &SelfAttention<B>) -> Option<AttentionPlan> {
        let [_, e] = attention.in_proj_weight.dims();
        Some(AttentionPlan {
            in_w: self.push(&attention.in_proj_weight),
            in_b: self.push(&attention.in_proj_bias),
            out_w: self.push(&attention.out_proj.weight),
            out_b: self.push(attention.out_proj.bias.as_ref()?),
            e,
            heads: attention.heads,
        })
    }
}

impl Plan {
    /// The plan of `encoder` and its parts; `None` for a module the fused kernels do not
    /// cover (no fusion or no graph embedding, a layer without convolution, an output
    /// projection without bias, more than 65,535 neighbours).
    pub(crate) fn of<B: Backend>(encoder: &Encoder<B>) -> Option<(Plan, Parts<'_, B>)> {
        let mut b = Builder {
            parts: Parts {
                params: Vec::new(),
                norms: Vec::new(),
            },
            len: 0,
        };
        let mut branches = Vec::new();
        if let Some(geometry) = &encoder.geometry {
            branches.push(b.branch(geometry, Input::Geometry, 0)?);
        }
        branches.push(b.branch(&encoder.centroid, Input::Centroid, 1)?);
        branches.push(b.branch(&encoder.semantic, Input::OneHot, 2)?);
        let branch_out: usize = branches
            .iter()
            .map(|br| br.layers.last().map_or(0, |l| l.d_out))
            .sum();
        let (fusion, d_model) = match (&encoder.fusion_attention, &encoder.fusion_conv) {
            (Some(attention), _) => {
                let window = branches.len();
                let attention = b.attention(attention)?;
                (
                    FusionPlan::Attention { attention, window },
                    attention.e / window,
                )
            }
            (None, Some(conv)) => {
                let [d_out, d_in, _] = conv.weight.dims();
                let weight = b.push(&conv.weight);
                let norm = b.norm(&conv.norm);
                let plan = FusionPlan::Conv { weight, d_in, norm };
                (plan, d_out)
            }
            (None, None) => return None,
        };
        let fused_in = match fusion {
            FusionPlan::Attention { attention, .. } => attention.e,
            FusionPlan::Conv { d_in, .. } => d_in,
        };
        let pooling = match (&encoder.pooling.attention, &encoder.pooling.weight_matrix) {
            (Some(attention), _) => PoolingPlan::Attention(b.attention(attention)?),
            (None, Some(w)) => PoolingPlan::SimGnn { weight: b.push(w) },
            (None, None) => return None,
        };
        let plan = Plan {
            branches,
            fusion,
            pooling,
            d_model,
            len: b.len,
            norms: b.parts.norms.len(),
        };
        (branch_out == fused_in).then_some((plan, b.parts))
    }
}
