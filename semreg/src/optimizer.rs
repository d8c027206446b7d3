//! Sparse Levenberg-Marquardt on a [`PoseGraph`]: analytic SE(3) Jacobians, a block-sparse
//! Hessian whose pattern is analysed once (faer's supernodal Cholesky), robust loop edges.

use crate::math::{
    Iso3, Mat3, Mat6, Vec6, adjoint, exp, log, renormalized, so3_right_jacobian_inverse,
};
use crate::pose_graph::{EdgeKind, PoseEdge, PoseGraph};
use crate::robust::RobustKernel;
use crate::{Error, Result};
use faer::Side;
use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Llt, SymbolicLlt};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
use rustc_hash::FxHashMap;
use serde::{Deserialize, Serialize};

/// Settings of the optimiser.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct OptimizerConfig {
    /// Levenberg-Marquardt iterations at most (per annealing stage).
    pub iterations: usize,
    /// Kernel of the loop edges.
    pub loop_kernel: RobustKernel,
    /// Graduated non-convexity: the kernel's Φ starts at the largest loop error (every loop
    /// trusted, least squares) and halves each stage down to its own value, so that loops
    /// far from a drifted initial guess are not switched off before the graph has moved.
    pub graduated: bool,
    /// Stops when the cost falls by less than this fraction.
    pub tolerance: f64,
}

impl Default for OptimizerConfig {
    /// 30 iterations a stage; DCS on loops with Φ = 16.8, the 99 % quantile of χ² with 6
    /// degrees of freedom (a loop consistent with its information keeps its full weight);
    /// graduated.
    fn default() -> Self {
        OptimizerConfig {
            iterations: 30,
            loop_kernel: RobustKernel::Dcs { phi: 16.8 },
            graduated: true,
            tolerance: 1e-6,
        }
    }
}

/// What an optimisation did.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OptimizationReport {
    /// Cost before (with the final kernel).
    pub initial_cost: f64,
    /// Cost after (with the final kernel).
    pub final_cost: f64,
    /// Iterations run in all.
    pub iterations: usize,
    /// The kernel weight of each loop edge at the end, in edge order (1: fully trusted).
    pub loop_weights: Vec<f64>,
}

/// The error `[t; θ]` of `Δ = Z⁻¹ Tᵢ⁻¹ Tⱼ` and its Jacobians for right perturbations
/// `T ← T exp(δ)` of both poses.
fn edge_error(edge: &PoseEdge, poses: &[Iso3]) -> (Vec6, Mat6, Mat6) {
    let (ti, tj) = (&poses[edge.from], &poses[edge.to]);
    let delta = edge.measurement.inverse() * ti.inverse() * tj;
    let e = log(&delta);
    let theta = nalgebra::Vector3::new(e[3], e[4], e[5]);
    // ∂e/∂ξ for Δ exp(ξ): blockdiag(R_Δ, Jr⁻¹(θ)).
    let mut d = Mat6::zeros();
    let r: Mat3 = delta.rotation.to_rotation_matrix().into_inner();
    d.fixed_view_mut::<3, 3>(0, 0).copy_from(&r);
    d.fixed_view_mut::<3, 3>(3, 3)
        .copy_from(&so3_right_jacobian_inverse(&theta));
    let jj = d;
    let ji = -d * adjoint(&(tj.inverse() * ti));
    (e, ji, jj)
}

/// The weight of an edge at error `e` under the loop kernel.
fn edge_weight(edge: &PoseEdge, e: &Vec6, kernel: &RobustKernel) -> (f64, f64) {
    let chi2 = (e.transpose() * edge.information * e)[0];
    match edge.kind {
        EdgeKind::Odometry => (1.0, chi2),
        EdgeKind::Loop => (kernel.weight(chi2), kernel.cost(chi2)),
    }
}

fn total_cost(graph: &PoseGraph, poses: &[Iso3], kernel: &RobustKernel) -> f64 {
    graph
        .edges
        .iter()
        .map(|edge| edge_weight(edge, &edge_error(edge, poses).0, kernel).1)
        .sum()
}

/// The lower-triangular block pattern of the Hessian over the free poses (all but pose 0),
/// laid out once.
struct HessianPattern {
    symbolic: SymbolicSparseColMat<usize>,
    /// Start of each column's entries of block (row block, column block), per column in the
    /// block.
    offsets: FxHashMap<(usize, usize), [usize; 6]>,
    nnz: usize,
}

impl HessianPattern {
    // `k`, the column inside a block, indexes the starts of every row block of that column.
    #[allow(clippy::needless_range_loop)]
    fn new(free: usize, edges: &[PoseEdge]) -> HessianPattern {
        let mut below: Vec<Vec<usize>> = vec![Vec::new(); free];
        for e in edges {
            if let (Some(a), Some(b)) = (e.from.checked_sub(1), e.to.checked_sub(1)) {
                let (hi, lo) = (a.max(b), a.min(b));
                below[lo].push(hi);
            }
        }
        let mut col_ptr = vec![0usize];
        let mut row_idx = Vec::new();
        let mut offsets = FxHashMap::default();
        for (cb, rows) in below.iter_mut().enumerate() {
            rows.sort_unstable();
            rows.dedup();
            let mut starts = vec![[0usize; 6]; rows.len() + 1];
            for k in 0..6 {
                let c = 6 * cb + k;
                starts[0][k] = row_idx.len();
                row_idx.extend(c..6 * cb + 6);
                for (slot, &rb) in rows.iter().enumerate() {
                    starts[slot + 1][k] = row_idx.len();
                    row_idx.extend(6 * rb..6 * rb + 6);
                }
                col_ptr.push(row_idx.len());
            }
            offsets.insert((cb, cb), starts[0]);
            for (slot, &rb) in rows.iter().enumerate() {
                offsets.insert((rb, cb), starts[slot + 1]);
            }
        }
        let n = 6 * free;
        let nnz = row_idx.len();
        HessianPattern {
            symbolic: SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx),
            offsets,
            nnz,
        }
    }

    /// Adds `block` to block (rb, cb) of the lower triangle (rb ≥ cb).
    fn add(&self, values: &mut [f64], rb: usize, cb: usize, block: &Mat6) {
        let Some(starts) = self.offsets.get(&(rb, cb)) else {
            return;
        };
        for (k, &start) in starts.iter().enumerate() {
            if rb == cb {
                for i in k..6 {
                    values[start + i - k] += block[(i, k)];
                }
            } else {
                for i in 0..6 {
                    values[start + i] += block[(i, k)];
                }
            }
        }
    }

    /// Position of diagonal entry `i` of free block `b`.
    fn diagonal(&self, b: usize, i: usize) -> Option<usize> {
        self.offsets.get(&(b, b)).map(|s| s[i])
    }
}

/// Optimises the graph's poses in place (pose 0 fixed).
///
/// # Errors
/// [`Error::Invalid`] for a malformed graph; [`Error::Numerical`] when the system cannot be
/// factorised at any damping.
pub fn optimize(graph: &mut PoseGraph, config: &OptimizerConfig) -> Result<OptimizationReport> {
    graph.validate()?;
    let final_kernel = config.loop_kernel;
    let initial_cost = total_cost(graph, &graph.poses, &final_kernel);
    let free = graph.poses.len().saturating_sub(1);
    if free == 0 || graph.edges.is_empty() {
        return Ok(report(graph, initial_cost, 0, &final_kernel));
    }
    let pattern = HessianPattern::new(free, &graph.edges);
    let symbolic = SymbolicLlt::try_new(pattern.symbolic.as_ref(), Side::Lower).map_err(|e| {
        Error::Numerical {
            what: "pose graph",
            reason: format!("symbolic factorisation: {e:?}"),
        }
    })?;
    let mut iterations = 0;
    for factor in graduation(graph, config) {
        let kernel = final_kernel.scaled(factor);
        iterations += levenberg_marquardt(graph, &pattern, &symbolic, &kernel, config)?;
    }
    Ok(report(graph, initial_cost, iterations, &final_kernel))
}

/// The factors on the kernel's Φ, stage by stage: from the largest loop χ² over Φ down by
/// halves to 1 (just 1 when not graduated).
fn graduation(graph: &PoseGraph, config: &OptimizerConfig) -> Vec<f64> {
    let RobustKernel::Dcs { phi } = config.loop_kernel else {
        return vec![1.0];
    };
    let largest = graph
        .edges
        .iter()
        .filter(|e| e.kind == EdgeKind::Loop)
        .map(|e| {
            let err = edge_error(e, &graph.poses).0;
            (err.transpose() * e.information * err)[0]
        })
        .fold(phi, f64::max);
    let mut factors = Vec::new();
    let mut factor = if config.graduated { largest / phi } else { 1.0 };
    while factor > 1.0 {
        factors.push(factor);
        factor /= 2.0;
    }
    factors.push(1.0);
    factors
}

fn report(
    graph: &PoseGraph,
    initial_cost: f64,
    iterations: usize,
    kernel: &RobustKernel,
) -> OptimizationReport {
    let loop_weights = graph
        .edges
        .iter()
        .filter(|e| e.kind == EdgeKind::Loop)
        .map(|e| edge_weight(e, &edge_error(e, &graph.poses).0, kernel).0)
        .collect();
    OptimizationReport {
        initial_cost,
        final_cost: total_cost(graph, &graph.poses, kernel),
        iterations,
        loop_weights,
    }
}

/// Runs LM iterations with a fixed kernel; returns how many were run.
fn levenberg_marquardt(
    graph: &mut PoseGraph,
    pattern: &HessianPattern,
    symbolic: &SymbolicLlt<usize>,
    kernel: &RobustKernel,
    config: &OptimizerConfig,
) -> Result<usize> {
    let free = graph.poses.len() - 1;
    let mut lambda = 1e-4;
    let mut cost = total_cost(graph, &graph.poses, kernel);
    let mut values = vec![0.0; pattern.nnz];
    let mut gradient = vec![0.0; 6 * free];
    for iteration in 0..config.iterations {
        // Normal equations H δ = -g at the current poses (kernel weights fixed: IRLS).
        values.iter_mut().for_each(|v| *v = 0.0);
        gradient.iter_mut().for_each(|v| *v = 0.0);
        for edge in &graph.edges {
            let (e, ji, jj) = edge_error(edge, &graph.poses);
            let w = edge_weight(edge, &e, kernel).0;
            let omega = edge.information * w;
            let blocks = [(edge.from, ji), (edge.to, jj)];
            for (node, j) in &blocks {
                let Some(b) = node.checked_sub(1) else {
                    continue;
                };
                let g = j.transpose() * omega * e;
                for k in 0..6 {
                    gradient[6 * b + k] += g[k];
                }
                pattern.add(&mut values, b, b, &(j.transpose() * omega * j));
            }
            if let (Some(a), Some(b)) = (edge.from.checked_sub(1), edge.to.checked_sub(1)) {
                let (rb, cb, jr, jc) = if a > b {
                    (a, b, &ji, &jj)
                } else {
                    (b, a, &jj, &ji)
                };
                pattern.add(&mut values, rb, cb, &(jr.transpose() * omega * jc));
            }
        }
        // Try steps with growing damping until the cost falls.
        let mut factorised = false;
        loop {
            let mut damped = values.clone();
            for b in 0..free {
                for i in 0..6 {
                    if let Some(p) = pattern.diagonal(b, i) {
                        damped[p] += lambda * damped[p].max(1e-6) + 1e-12;
                    }
                }
            }
            let step = solve(pattern, symbolic, &damped, &gradient);
            factorised |= step.is_some();
            let candidate: Option<Vec<Iso3>> = step.map(|delta| {
                let mut poses = graph.poses.clone();
                for b in 0..free {
                    let d = Vec6::from_fn(|k, _| delta[6 * b + k]);
                    poses[b + 1] = renormalized(poses[b + 1] * exp(&d));
                }
                poses
            });
            if let Some(poses) = candidate {
                let new_cost = total_cost(graph, &poses, kernel);
                if new_cost.is_finite() && new_cost <= cost {
                    graph.poses = poses;
                    let relative = (cost - new_cost) / cost.max(1e-300);
                    cost = new_cost;
                    lambda = (lambda / 3.0).max(1e-12);
                    if relative < config.tolerance {
                        return Ok(iteration + 1);
                    }
                    break;
                }
            }
            lambda *= 4.0;
            if lambda > 1e12 {
                if !factorised {
                    return Err(Error::Numerical {
                        what: "pose graph",
                        reason: "the normal equations have no finite solution at any damping"
                            .into(),
                    });
                }
                // No step lowers the cost: at a minimum for this kernel.
                return Ok(iteration + 1);
            }
        }
    }
    Ok(config.iterations)
}

/// Solves `H δ = -g` for the damped lower-triangular `values`; `None` when the matrix is not
/// positive definite.
fn solve(
    pattern: &HessianPattern,
    symbolic: &SymbolicLlt<usize>,
    values: &[f64],
    gradient: &[f64],
) -> Option<Vec<f64>> {
    let h = SparseColMatRef::new(pattern.symbolic.as_ref(), values);
    let llt = Llt::try_new_with_symbolic(symbolic.clone(), h, Side::Lower).ok()?;
    let mut rhs = faer::Mat::from_fn(gradient.len(), 1, |i, _| -gradient[i]);
    llt.solve_in_place(rhs.as_mut());
    let delta: Vec<f64> = (0..gradient.len()).map(|i| rhs[(i, 0)]).collect();
    delta.iter().all(|v| v.is_finite()).then_some(delta)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pose_graph::information;

    #[test]
    fn a_single_edge_moves_the_free_pose_onto_its_measurement() {
        let measurement = Iso3::new(
            nalgebra::Vector3::new(2.0, -1.0, 0.5),
            nalgebra::Vector3::new(0.3, -0.2, 1.0),
        );
        let mut graph = PoseGraph {
            poses: vec![Iso3::identity(), Iso3::translation(5.0, 5.0, 5.0)],
            edges: Vec::new(),
        };
        graph
            .add_edge(PoseEdge {
                from: 0,
                to: 1,
                measurement,
                information: information(0.1, 0.1),
                kind: EdgeKind::Odometry,
            })
            .unwrap();
        let report = optimize(&mut graph, &OptimizerConfig::default()).unwrap();
        let (dt, dr) = crate::math::pose_difference(&graph.poses[1], &measurement);
        assert!(dt < 1e-6 && dr < 1e-6, "{dt} {dr} {report:?}");
    }
}
