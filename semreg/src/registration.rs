//! Semantic registration: class-weighted point-to-line and point-to-plane distances to
//! same-label neighbours, minimised over SE(3) by Gauss-Newton with a Huber kernel and a few
//! rounds of re-association.

use crate::cloud::LabelledCloud;
use crate::correspondence::{LabelIndex, Line, Plane, fit_line, fit_plane};
use crate::features::Features;
use crate::fitness::Fitness;
use crate::math::{Iso3, Mat6, Vec3, Vec6, exp, renormalized, skew};
use crate::semantics::ClassPolicy;
use crate::uncertainty::PoseUncertainty;
use crate::{Error, Result};
use nalgebra::{Matrix3x6, Point3, RowVector6};
use serde::{Deserialize, Serialize};

/// Same-label neighbours that define a line or a plane.
const NEIGHBOURS: usize = 5;

/// Settings of one registration.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RegistrationConfig {
    /// Rounds of association (nearest neighbours, line and plane fits).
    pub associations: usize,
    /// Gauss-Newton steps per association.
    pub steps: usize,
    /// The 5th neighbour must be closer than this (m²).
    pub max_neighbour_distance_sq: f32,
    /// A line needs its largest scatter eigenvalue above this times the second.
    pub line_dominance: f64,
    /// A plane needs its neighbours within this distance (m).
    pub plane_max_offset: f64,
    /// Huber kernel threshold (m).
    pub huber: f64,
    /// Fewer correspondences than this is an error.
    pub min_correspondences: usize,
    /// A step smaller than this (m and rad) ends the solve.
    pub convergence: f64,
    /// A round of association whose steps moved the pose by less than this in all (m and
    /// rad) ends the solve: re-associating would find nearly the same neighbours. 0: only
    /// [`RegistrationConfig::convergence`] ends it early.
    pub settled: f64,
    /// Residuals below this (m) count as inliers of the fitness.
    pub inlier_distance: f64,
    /// A registration whose translation is this uncertain (standard deviation along the
    /// worst direction, m) is not well conditioned.
    pub max_translation_std: f64,
    /// A registration whose rotation is this uncertain (standard deviation about the worst
    /// axis, rad) is not well conditioned.
    pub max_rotation_std: f64,
    /// The residual standard deviation is taken as at least this (m): the sensor's noise
    /// floor, so that a noise-free fit is not infinitely certain.
    pub min_residual_std: f64,
}

impl Default for RegistrationConfig {
    /// F-LOAM's association limits (1 m², eigenvalue ratio 3, 0.2 m plane offset, Huber
    /// 0.1 m); up to 10 association rounds of 2 steps, ending early at convergence. Well
    /// conditioned: the worst direction known to 5 cm and 0.5° (one standard deviation), with
    /// residuals of at least 1 cm; a scan of a real street is known to a few millimetres
    /// and a few thousandths of a degree, a corridor along one axis to kilometres.
    fn default() -> Self {
        RegistrationConfig {
            associations: 10,
            steps: 2,
            max_neighbour_distance_sq: 1.0,
            line_dominance: 3.0,
            plane_max_offset: 0.2,
            huber: 0.1,
            min_correspondences: 20,
            convergence: 1e-4,
            settled: 0.0,
            inlier_distance: 0.2,
            max_translation_std: 0.05,
            max_rotation_std: 0.5f64.to_radians(),
            min_residual_std: 0.01,
        }
    }
}

impl RegistrationConfig {
    /// Scan-to-map odometry's settings: rounds of up to 8 steps, and no new round once a
    /// round moved the pose by less than 5 mm (and rad) in all. The constant-velocity
    /// prediction usually starts within centimetres of the answer, so two or three rounds
    /// do; a poor prediction (a jolt, or the identity for the second scan) gets up to 20.
    /// With 1 m neighbourhoods a round closes only part of a larger error: from the
    /// identity, the 1.53 m between the first two scans of real KITTI 02 took 15 rounds
    /// (10 stopped 0.42 m short, for an ATE of 0.095 m over its first 10 frames instead of
    /// 0.015 m).
    pub fn odometry() -> RegistrationConfig {
        RegistrationConfig {
            associations: 20,
            steps: 8,
            settled: 0.005,
            ..RegistrationConfig::default()
        }
    }
}

/// A registration target: one same-label index over its edges and one over its surfaces.
pub struct Target {
    /// Edge points by label.
    pub edges: LabelIndex,
    /// Surface points by label.
    pub surfaces: LabelIndex,
}

impl Target {
    /// Indexes a feature cloud.
    pub fn new(features: &Features) -> Target {
        Target {
            edges: LabelIndex::new(&features.edges),
            surfaces: LabelIndex::new(&features.surfaces),
        }
    }
}

/// The outcome of a registration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Registration {
    /// The pose of the source in the target's frame.
    pub pose: Iso3,
    /// How well the source fits the target at `pose`.
    pub fitness: Fitness,
    /// Whether the solve ended by convergence (a step below `convergence` or a round
    /// below `settled`) rather than by running out of rounds.
    pub converged: bool,
    /// The covariance of `pose` (left perturbation, `[translation; rotation]`).
    pub uncertainty: PoseUncertainty,
    /// Whether every direction of the pose is known within the configured standard
    /// deviations (a corridor or a single wall is not: some direction is unconstrained).
    pub well_conditioned: bool,
}

/// One residual: a source point (in the source frame) and what it should lie on.
#[derive(Clone, Copy, Debug)]
enum Term {
    Line(Vec3, Line, f64),
    Plane(Vec3, Plane, f64),
}

/// Registers `source` to `target` starting from `initial`.
///
/// # Errors
/// [`Error::TooFewCorrespondences`] when fewer than `config.min_correspondences` points find
/// a line or plane of their label; [`Error::Numerical`] when a step is not finite.
pub fn register(
    source: &Features,
    target: &Target,
    policy: &ClassPolicy,
    initial: &Iso3,
    config: &RegistrationConfig,
) -> Result<Registration> {
    let mut pose = *initial;
    let mut converged = false;
    let mut terms = Vec::new();
    for _ in 0..config.associations.max(1) {
        terms = associate(source, target, policy, &pose, config);
        if terms.len() < config.min_correspondences {
            return Err(Error::TooFewCorrespondences {
                found: terms.len(),
                needed: config.min_correspondences,
            });
        }
        let mut first_step = None;
        let mut moved = 0.0;
        for _ in 0..config.steps.max(1) {
            let (h, g) = normal_equations(&terms, &pose, config.huber);
            let delta = solve_step(&h, &g)?;
            pose = renormalized(exp(&delta) * pose);
            first_step.get_or_insert(delta.norm());
            moved += delta.norm();
            if delta.norm() < config.convergence {
                break;
            }
        }
        // Re-associating would change nothing once the first step of a round is tiny, and
        // little once the whole round moved the pose less than `settled`.
        if first_step.is_some_and(|d| d < config.convergence) || moved < config.settled {
            converged = true;
            break;
        }
    }
    // The last round's correspondences, at the final pose (re-associating there would
    // cost a round and change little: the last step was the smallest).
    let residuals: Vec<f64> = terms.iter().map(|t| residual(t, &pose).1.abs()).collect();
    let fitness = Fitness::new(
        &residuals,
        source.edges.len() + source.surfaces.len(),
        config.inlier_distance,
    );
    let uncertainty = uncertainty(&terms, &residuals, &pose, config);
    let well_conditioned = uncertainty.translation_std() <= config.max_translation_std
        && uncertainty.rotation_std() <= config.max_rotation_std;
    Ok(Registration {
        pose,
        fitness,
        converged,
        uncertainty,
        well_conditioned,
    })
}

/// Finds the line or plane of each source point's same-label neighbours at `pose`.
fn associate(
    source: &Features,
    target: &Target,
    policy: &ClassPolicy,
    pose: &Iso3,
    config: &RegistrationConfig,
) -> Vec<Term> {
    let mut terms = Vec::with_capacity(source.edges.len() + source.surfaces.len());
    let pose32 = pose.cast::<f32>();
    let local = |p: &[f32; 3]| Vec3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2]));
    let d2 = config.max_neighbour_distance_sq;
    for (p, q, label) in moved(&source.edges, &pose32) {
        let Some(near) = target.edges.nearest::<NEIGHBOURS>(label, &q, d2) else {
            continue;
        };
        if let Some(line) = fit_line(&near, config.line_dominance) {
            terms.push(Term::Line(local(p), line, policy.weight(label)));
        }
    }
    for (p, q, label) in moved(&source.surfaces, &pose32) {
        let Some(near) = target.surfaces.nearest::<NEIGHBOURS>(label, &q, d2) else {
            continue;
        };
        if let Some(plane) = fit_plane(&near, config.plane_max_offset) {
            terms.push(Term::Plane(local(p), plane, policy.weight(label)));
        }
    }
    terms
}

/// Each point of `cloud` with its position moved by `pose` and its label.
fn moved<'a>(
    cloud: &'a LabelledCloud,
    pose: &'a nalgebra::Isometry3<f32>,
) -> impl Iterator<Item = (&'a [f32; 3], [f32; 3], u8)> + 'a {
    cloud
        .points
        .iter()
        .zip(&cloud.labels)
        .map(move |(p, &label)| {
            let q = pose * Point3::new(p[0], p[1], p[2]);
            (p, [q.x, q.y, q.z], label)
        })
}

/// The point of a term moved by `pose`, and its signed (plane) or unsigned (line) distance.
fn residual(term: &Term, pose: &Iso3) -> (Vec3, f64) {
    match term {
        Term::Line(p, line, _) => {
            let q = pose * Point3::from(*p);
            let d = q.coords - line.point;
            let off = d - line.direction * line.direction.dot(&d);
            (q.coords, off.norm())
        }
        Term::Plane(p, plane, _) => {
            let q = pose * Point3::from(*p);
            (q.coords, (q.coords - plane.point).dot(&plane.normal))
        }
    }
}

/// Gauss-Newton normal equations `H δ = -g` for a left perturbation `exp(δ) T`, each term
/// weighted by its class weight and the Huber kernel.
fn normal_equations(terms: &[Term], pose: &Iso3, huber: f64) -> (Mat6, Vec6) {
    let mut h = Mat6::zeros();
    let mut g = Vec6::zeros();
    let huber_weight = |r: f64| {
        if r.abs() <= huber {
            1.0
        } else {
            huber / r.abs()
        }
    };
    for term in terms {
        let (q, r) = residual(term, pose);
        match term {
            Term::Line(_, line, class_weight) => {
                // e = P (q - c), de/dδ = P [I, -[q]×], P = I - d dᵀ.
                let p = nalgebra::Matrix3::identity() - line.direction * line.direction.transpose();
                let e = p * (q - line.point);
                let mut j = Matrix3x6::zeros();
                j.fixed_view_mut::<3, 3>(0, 0).copy_from(&p);
                j.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-p * skew(&q)));
                let w = class_weight * huber_weight(r);
                h += w * j.transpose() * j;
                g += w * j.transpose() * e;
            }
            Term::Plane(_, plane, class_weight) => {
                // r = n·(q - c), dr/dδ = [nᵀ, (q × n)ᵀ].
                let n = plane.normal;
                let qn = q.cross(&n);
                let j = RowVector6::new(n.x, n.y, n.z, qn.x, qn.y, qn.z);
                let w = class_weight * huber_weight(r);
                h += w * j.transpose() * j;
                g += w * j.transpose() * r;
            }
        }
    }
    (h, g)
}

/// The covariance of the estimate from the final correspondences: `σ̂² H⁻¹`, with `σ̂²`
/// the mean squared residual (at least the configured floor) over `n - 6` degrees of
/// freedom.
fn uncertainty(
    terms: &[Term],
    residuals: &[f64],
    pose: &Iso3,
    config: &RegistrationConfig,
) -> PoseUncertainty {
    let (h, _) = normal_equations(terms, pose, config.huber);
    let dof = residuals.len().saturating_sub(6).max(1) as f64;
    let sigma_sq = (residuals.iter().map(|r| r * r).sum::<f64>() / dof)
        .max(config.min_residual_std * config.min_residual_std);
    PoseUncertainty::new(&h, sigma_sq)
}

/// Solves `(H + εI) δ = -g`, with a little damping so that an unconstrained direction does
/// not move.
fn solve_step(h: &Mat6, g: &Vec6) -> Result<Vec6> {
    let damping = 1e-9 * h.trace().max(1e-12);
    let damped = h + Mat6::identity() * damping;
    let delta = damped
        .cholesky()
        .map(|c| c.solve(&(-g)))
        .ok_or_else(|| Error::Numerical {
            what: "registration",
            reason: "normal equations are not positive definite".into(),
        })?;
    if delta.iter().all(|v| v.is_finite()) {
        Ok(delta)
    } else {
        Err(Error::Numerical {
            what: "registration",
            reason: "non-finite step".into(),
        })
    }
}
