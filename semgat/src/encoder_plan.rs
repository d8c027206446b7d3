//! The encoder laid out for the kernels: its parameters collected into the flat vector of a
//! [`Plan`], and its batch norms, whose running statistics the fused pass updates.

use crate::encoder::Encoder;
use crate::fused::Parts;
use crate::kernels::gat::GatShape;
use crate::kernels::plan::{
    AttentionPlan, BranchPlan, ConvPlan, FusionPlan, Input, LayerPlan, NormPlan, Plan, PoolingPlan,
    Slot,
};
use crate::{Branch, SelfAttention};
use burn::module::Param;
use burn::nn::BatchNorm;
use burn::prelude::*;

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

impl<B: Backend> Encoder<B> {
    /// The kernels' plan of this encoder and its parts; `None` for a module the fused
    /// kernels do not cover (no fusion or no graph embedding, a layer without convolution,
    /// an output projection without bias, more than 65,535 neighbours).
    pub(crate) fn kernel_plan(&self) -> Option<(Plan, Parts<'_, B>)> {
        let encoder = self;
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
