//! The two graph convolutions as the layer driver ([`super::layers`]) runs them: GAT
//! ([`super::gat`]) and EdgeConv ([`super::edge`]) behind one [`ConvKernel`], each with its
//! weights in its kernels' layout, the rows of one task of graphs at a time.

use super::activation::SLOPE;
use super::edge;
use super::gat::{self, Chunk, GatShape};
use super::norm::{NormGrad, NormMap, normalise, row_input_grad, row_sums, task_grad_sums};
use super::plan::{BranchPlan, LayerPlan, Slot};
use crate::dropout::Mask;

const SLOPE_F32: f32 = SLOPE as f32;

/// The row widths of a layer's tape buffers (0 for a buffer the convolution does not keep).
#[derive(Clone, Copy, Debug)]
pub(crate) struct TapeWidths {
    /// The projections `P | Q`.
    pub y: usize,
    /// GAT's attention scores `sp | sq`.
    pub scores: usize,
    /// GAT's output before the batch norm.
    pub z: usize,
    /// EdgeConv's winning neighbours.
    pub argmax: usize,
}

/// One task's rows of a layer's tape (see [`TapeWidths`] for the buffers).
#[derive(Clone, Copy)]
pub(crate) struct TaskTape<'a> {
    /// The task's graphs and their rows' neighbours.
    pub chunk: Chunk<'a>,
    pub y: &'a [f32],
    pub scores: &'a [f32],
    pub z: &'a [f32],
    pub argmax: &'a [u16],
}

/// One task's rows of a layer's tape, being written.
pub(crate) struct TaskTapeMut<'a> {
    /// The task's graphs and their rows' neighbours.
    pub chunk: Chunk<'a>,
    pub y: &'a mut [f32],
    pub scores: &'a mut [f32],
    pub z: &'a mut [f32],
    pub argmax: &'a mut [u16],
}

/// A graph convolution as the layer's driver runs it, one task of graphs at a time.
pub(crate) trait ConvKernel: Sync {
    /// The row widths of the tape it keeps.
    fn widths(&self) -> TapeWidths;

    /// Values per channel its batch norm normalises over `rows` rows of `k` neighbours.
    fn norm_count(&self, rows: usize, k: usize) -> usize;

    /// Convolves a task's input rows `h` up to the batch norm, into the task's tape.
    fn convolve(&self, h: &[f32], tape: TaskTapeMut<'_>);

    /// Per channel, a task's sum of `x - centre` (`power` 1) or of its square (`power` 2)
    /// over the values the batch norm normalises.
    fn centred_sums(&self, tape: TaskTape<'_>, centre: &[f32], power: u8) -> Vec<f64>;

    /// A task's output from the batch norm's map (LeakyReLU and the mask, elements `first..`
    /// of it, included), and whatever the tape keeps of it.
    fn output(
        &self,
        tape: TaskTapeMut<'_>,
        map: &NormMap,
        mask: Option<(&Mask, usize)>,
        out: &mut [f32],
    );

    /// A task's contributions to the batch sums `(g_beta, g_gamma)`, from `g_out` at its
    /// output.
    fn grad_sums(
        &self,
        tape: TaskTape<'_>,
        map: &NormMap,
        g_out: &[f32],
        mask: Option<(&Mask, usize)>,
    ) -> (Vec<f64>, Vec<f64>);

    /// A task's backward pass: its parameters' gradients (one buffer per parameter), and its
    /// input gradient into `g_h` when wanted.
    #[allow(clippy::too_many_arguments)]
    fn backward(
        &self,
        h: &[f32],
        tape: TaskTape<'_>,
        map: &NormMap,
        grad: &NormGrad,
        g_out: &[f32],
        mask: Option<(&Mask, usize)>,
        g_h: Option<&mut [f32]>,
    ) -> Vec<Vec<f32>>;

    /// Adds the batch's parameter gradients (the tasks' summed) to `grads`.
    fn add_grads(&self, total: Vec<Vec<f32>>, grads: &mut [f32]);
}

/// The GAT convolution ([`gat`]) with the layer's weights in the kernels' layout.
pub(crate) struct GatKernel<'a> {
    shape: GatShape,
    branch: &'a BranchPlan,
    layer: &'a LayerPlan,
    weights: Slot,
    a_slot: Slot,
    /// `[W_c | W_n]` (`[F, 2F']`), both halves' columns head-minor.
    w: Vec<f32>,
    /// `[c, H]`.
    a: &'a [f32],
}

impl<'a> GatKernel<'a> {
    /// The kernel of a GAT layer of `branch` with weights `weights` and `a` in `params`.
    pub(crate) fn new(
        branch: &'a BranchPlan,
        layer: &'a LayerPlan,
        weights: Slot,
        a: Slot,
        shape: GatShape,
        params: &'a [f32],
    ) -> Self {
        let w_cat = branch
            .order
            .split_host(weights.of(params), layer.d_in, layer.d_out);
        GatKernel {
            shape,
            branch,
            layer,
            weights,
            a_slot: a,
            w: shape.head_minor(&w_cat),
            a: a.of(params),
        }
    }
}

impl ConvKernel for GatKernel<'_> {
    fn widths(&self) -> TapeWidths {
        let d_out = self.shape.d_out();
        TapeWidths {
            y: 2 * d_out,
            scores: 2 * self.shape.heads,
            z: d_out,
            argmax: 0,
        }
    }

    fn norm_count(&self, rows: usize, _k: usize) -> usize {
        rows
    }

    fn convolve(&self, h: &[f32], tape: TaskTapeMut<'_>) {
        let TaskTapeMut {
            chunk,
            y,
            scores,
            z,
            ..
        } = tape;
        gat::forward(
            h, self.shape, &self.w, self.a, chunk, SLOPE_F32, y, scores, z,
        );
    }

    fn centred_sums(&self, tape: TaskTape<'_>, centre: &[f32], power: u8) -> Vec<f64> {
        row_sums(tape.z, centre, power)
    }

    fn output(
        &self,
        tape: TaskTapeMut<'_>,
        map: &NormMap,
        mask: Option<(&Mask, usize)>,
        out: &mut [f32],
    ) {
        normalise(tape.z, map, SLOPE_F32, mask, out);
    }

    fn grad_sums(
        &self,
        tape: TaskTape<'_>,
        map: &NormMap,
        g_out: &[f32],
        mask: Option<(&Mask, usize)>,
    ) -> (Vec<f64>, Vec<f64>) {
        task_grad_sums(tape.z, g_out, map, SLOPE_F32, mask)
    }

    fn backward(
        &self,
        h: &[f32],
        tape: TaskTape<'_>,
        map: &NormMap,
        grad: &NormGrad,
        g_out: &[f32],
        mask: Option<(&Mask, usize)>,
        g_h: Option<&mut [f32]>,
    ) -> Vec<Vec<f32>> {
        let shape = self.shape;
        let mut g_z = vec![0f32; g_out.len()];
        row_input_grad(tape.z, g_out, map, grad, SLOPE_F32, mask, &mut g_z);
        let mut g_w = vec![0f32; shape.d_in * 2 * shape.d_out()];
        let mut g_a = vec![0f32; shape.channels * shape.heads];
        let saved = gat::Saved {
            y: tape.y,
            scores: tape.scores,
            z: tape.z,
        };
        let grads = gat::Grads {
            h: g_h,
            w: &mut g_w,
            a: &mut g_a,
        };
        gat::backward(
            h, saved, &g_z, shape, &self.w, self.a, tape.chunk, SLOPE_F32, grads,
        );
        vec![g_w, g_a]
    }

    fn add_grads(&self, total: Vec<Vec<f32>>, grads: &mut [f32]) {
        let mut total = total.into_iter();
        if let Some(g_w) = total.next() {
            // The kernels' columns are head-minor.
            let g_cat = self.shape.layer_order(&g_w);
            let (d_in, d_out) = (self.layer.d_in, self.layer.d_out);
            let g = self.branch.order.split_host_grad(&g_cat, d_in, d_out);
            self.weights.add(grads, &g);
        }
        if let Some(g_a) = total.next() {
            self.a_slot.add(grads, &g_a);
        }
    }
}

/// The EdgeConv convolution ([`edge`]) with the layer's weight in the kernels' layout.
pub(crate) struct EdgeKernel<'a> {
    branch: &'a BranchPlan,
    layer: &'a LayerPlan,
    weight: Slot,
    /// `[W_c | W_n]` (`[F, 2F']`).
    w_cat: Vec<f32>,
}

impl<'a> EdgeKernel<'a> {
    /// The kernel of an EdgeConv layer of `branch` with weight `weight` in `params`.
    pub(crate) fn new(
        branch: &'a BranchPlan,
        layer: &'a LayerPlan,
        weight: Slot,
        params: &[f32],
    ) -> Self {
        let (d_in, d_out) = (layer.d_in, layer.d_out);
        // torch's [F', 2F] to [2F, F'].
        let w = weight.of(params);
        let t: Vec<f32> = (0..2 * d_in * d_out)
            .map(|i| w[(i % d_out) * 2 * d_in + i / d_out])
            .collect();
        EdgeKernel {
            branch,
            layer,
            weight,
            w_cat: branch.order.split_host(&t, d_in, d_out),
        }
    }
}

impl ConvKernel for EdgeKernel<'_> {
    fn widths(&self) -> TapeWidths {
        let d_out = self.layer.d_out;
        TapeWidths {
            y: 2 * d_out,
            scores: 0,
            z: 0,
            argmax: d_out,
        }
    }

    fn norm_count(&self, rows: usize, k: usize) -> usize {
        rows * k
    }

    fn convolve(&self, h: &[f32], tape: TaskTapeMut<'_>) {
        edge::project(h, self.layer.d_in, &self.w_cat, tape.y);
    }

    fn centred_sums(&self, tape: TaskTape<'_>, centre: &[f32], power: u8) -> Vec<f64> {
        edge::edge_sums(tape.y, tape.chunk, centre, power)
    }

    fn output(
        &self,
        tape: TaskTapeMut<'_>,
        map: &NormMap,
        mask: Option<(&Mask, usize)>,
        out: &mut [f32],
    ) {
        edge::max_out(tape.y, tape.chunk, map, SLOPE_F32, mask, out, tape.argmax);
    }

    fn grad_sums(
        &self,
        tape: TaskTape<'_>,
        map: &NormMap,
        g_out: &[f32],
        mask: Option<(&Mask, usize)>,
    ) -> (Vec<f64>, Vec<f64>) {
        edge::grad_sums(tape.y, tape.chunk, map, tape.argmax, g_out, SLOPE_F32, mask)
    }

    fn backward(
        &self,
        h: &[f32],
        tape: TaskTape<'_>,
        map: &NormMap,
        grad: &NormGrad,
        g_out: &[f32],
        mask: Option<(&Mask, usize)>,
        g_h: Option<&mut [f32]>,
    ) -> Vec<Vec<f32>> {
        let (d_in, d_out) = (self.layer.d_in, self.layer.d_out);
        let mut g_w = vec![0f32; d_in * 2 * d_out];
        let grads = edge::EdgeGrads {
            h: g_h,
            w_cat: &mut g_w,
        };
        edge::backward(
            h,
            d_in,
            tape.y,
            &self.w_cat,
            tape.chunk,
            map,
            grad,
            tape.argmax,
            g_out,
            SLOPE_F32,
            mask,
            grads,
        );
        vec![g_w]
    }

    fn add_grads(&self, total: Vec<Vec<f32>>, grads: &mut [f32]) {
        let Some(g_cat) = total.into_iter().next() else {
            return;
        };
        let (d_in, d_out) = (self.layer.d_in, self.layer.d_out);
        let g = self.branch.order.split_host_grad(&g_cat, d_in, d_out); // [2F, F']
        let t: Vec<f32> = (0..2 * d_in * d_out)
            .map(|i| g[(i % (2 * d_in)) * d_out + i / (2 * d_in)])
            .collect();
        self.weight.add(grads, &t);
    }
}
