//! Batching [`ModelInput`]s into the networks' tensors.

use crate::{Error, Result};
use burn::prelude::*;
use semgraph::{BBOX_CHANNELS, CENTROID_CHANNELS, ModelInput};
use serde::{Deserialize, Serialize};

/// The geometry descriptor of the geometry branch (ablation "GEO" and its descriptor).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Geometry {
    /// The node's box, `[x_lo, x_hi, y_lo, y_hi, z_lo, z_hi]` (the paper).
    BBox,
    /// The node's FPFH descriptor (33 values).
    Fpfh,
}

impl Geometry {
    /// Input channels of the descriptor.
    pub fn channels(self) -> usize {
        match self {
            Geometry::BBox => semgraph::BBOX_CHANNELS,
            Geometry::Fpfh => semgraph::FPFH_LEN,
        }
    }
}

/// A batch of graphs as node-major tensors.
#[derive(Clone, Debug)]
pub struct GraphBatch<B: Backend> {
    /// `[batch, nodes, 6 | 33]`: the geometry input (bbox or FPFH), when the model uses one.
    pub geometry: Option<Tensor<B, 3>>,
    /// `[batch, nodes, 3]`: node centroids.
    pub centroid: Tensor<B, 3>,
    /// `[batch, nodes, classes]`: one-hot node classes.
    pub one_hot: Tensor<B, 3>,
}

impl<B: Backend> GraphBatch<B> {
    /// Stacks `inputs` (all with the same node count) into one batch, with the geometry
    /// channels `geometry` selects.
    ///
    /// # Errors
    /// [`Error::Input`] when the batch is empty, the inputs disagree in node count or class
    /// count, or FPFH geometry is asked for and an input has no descriptor.
    pub fn new(
        inputs: &[&ModelInput],
        geometry: Option<Geometry>,
        device: &B::Device,
    ) -> Result<Self> {
        let first = inputs
            .first()
            .ok_or_else(|| Error::Input("empty batch".into()))?;
        let nodes = first.node_num;
        let classes = first.one_hot.len() / nodes.max(1);
        for input in inputs {
            if input.node_num != nodes
                || input.one_hot.len() != classes * nodes
                || input.bbox.len() != BBOX_CHANNELS * nodes
                || input.centroid.len() != CENTROID_CHANNELS * nodes
            {
                return Err(Error::Input(format!(
                    "inputs of {} and {} nodes (or channel counts) in one batch",
                    nodes, input.node_num
                )));
            }
        }
        let stack = |rows: &dyn Fn(&ModelInput) -> Option<&[f32]>, channels: usize| {
            let mut out = Vec::with_capacity(inputs.len() * nodes * channels);
            for input in inputs {
                let rows = rows(input)
                    .filter(|r| r.len() == channels * nodes)
                    .ok_or_else(|| {
                        Error::Input(
                            "an input lacks the descriptor rows (FPFH) or has too few".into(),
                        )
                    })?;
                // Channel rows [channels, nodes] -> node rows [nodes, channels].
                for n in 0..nodes {
                    out.extend((0..channels).map(|c| rows[c * nodes + n]));
                }
            }
            Ok::<_, Error>(Tensor::<B, 3>::from_data(
                TensorData::new(out, [inputs.len(), nodes, channels]),
                device,
            ))
        };
        let geometry = match geometry {
            None => None,
            Some(Geometry::BBox) => Some(stack(&|i| Some(&i.bbox), BBOX_CHANNELS)?),
            Some(Geometry::Fpfh) => {
                let len = first
                    .descriptor
                    .as_ref()
                    .map_or(0, |d| d.len() / nodes.max(1));
                Some(stack(&|i| i.descriptor.as_deref(), len.max(1))?)
            }
        };
        Ok(GraphBatch {
            geometry,
            centroid: stack(&|i| Some(&i.centroid), CENTROID_CHANNELS)?,
            one_hot: stack(&|i| Some(&i.one_hot), classes)?,
        })
    }

    /// Number of graphs in the batch.
    pub fn len(&self) -> usize {
        self.centroid.dims()[0]
    }

    /// Whether the batch holds no graph.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

impl<B: Backend> GraphBatch<B> {
    /// The graphs of `a` followed by those of `b`.
    pub fn cat(a: &Self, b: &Self) -> Self {
        GraphBatch {
            geometry: match (&a.geometry, &b.geometry) {
                (Some(x), Some(y)) => Some(Tensor::cat(vec![x.clone(), y.clone()], 0)),
                _ => None,
            },
            centroid: Tensor::cat(vec![a.centroid.clone(), b.centroid.clone()], 0),
            one_hot: Tensor::cat(vec![a.one_hot.clone(), b.one_hot.clone()], 0),
        }
    }
}
