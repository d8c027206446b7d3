//! A pose graph over SE(3): poses, odometry edges and loop edges with information matrices.

use crate::math::{Iso3, Mat6};
use crate::{Error, Result};
use serde::{Deserialize, Serialize};

/// What an edge comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum EdgeKind {
    /// Consecutive poses of the odometry.
    Odometry,
    /// A verified loop closure (robust kernel applies).
    Loop,
}

/// A relative-pose measurement `from⁻¹ · to = measurement`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoseEdge {
    /// Index of the first pose.
    pub from: usize,
    /// Index of the second pose.
    pub to: usize,
    /// The measured pose of `to` in the frame of `from`.
    pub measurement: Iso3,
    /// Information matrix of the error `[translation; rotation vector]`.
    pub information: Mat6,
    /// Odometry or loop.
    pub kind: EdgeKind,
}

/// Poses and the edges between them; pose 0 is held fixed by the optimiser.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PoseGraph {
    /// The current pose estimates.
    pub poses: Vec<Iso3>,
    /// The measurements.
    pub edges: Vec<PoseEdge>,
}

/// Diagonal information from standard deviations of translation (m) and rotation (rad).
pub fn information(sigma_translation: f64, sigma_rotation: f64) -> Mat6 {
    let t = 1.0 / (sigma_translation * sigma_translation);
    let r = 1.0 / (sigma_rotation * sigma_rotation);
    Mat6::from_diagonal(&nalgebra::Vector6::new(t, t, t, r, r, r))
}

impl PoseGraph {
    /// A graph whose poses are `poses`, chained by odometry edges with `information`.
    pub fn from_odometry(poses: &[Iso3], information: Mat6) -> PoseGraph {
        let edges = poses
            .windows(2)
            .enumerate()
            .map(|(i, w)| PoseEdge {
                from: i,
                to: i + 1,
                measurement: w[0].inverse() * w[1],
                information,
                kind: EdgeKind::Odometry,
            })
            .collect();
        PoseGraph {
            poses: poses.to_vec(),
            edges,
        }
    }

    /// Adds an edge after checking its indices and information.
    ///
    /// # Errors
    /// [`Error::Invalid`] when an index is out of range, the edge joins a pose to itself, the
    /// measurement is not finite or the information matrix is not finite, symmetric and
    /// positive semi-definite.
    pub fn add_edge(&mut self, edge: PoseEdge) -> Result<()> {
        self.check_edge(&edge)?;
        self.edges.push(edge);
        Ok(())
    }

    /// Checks every pose (finite) and every edge (see [`PoseGraph::add_edge`]).
    ///
    /// # Errors
    /// As [`PoseGraph::add_edge`], and [`Error::Invalid`] for a pose that is not finite.
    pub fn validate(&self) -> Result<()> {
        if let Some(i) = self.poses.iter().position(|p| !is_finite(p)) {
            return Err(Error::invalid(format!("pose {i}"), "not finite"));
        }
        self.edges.iter().try_for_each(|e| self.check_edge(e))
    }

    fn check_edge(&self, edge: &PoseEdge) -> Result<()> {
        let n = self.poses.len();
        let context = || format!("edge {} -> {}", edge.from, edge.to);
        if edge.from >= n || edge.to >= n || edge.from == edge.to {
            return Err(Error::invalid(context(), format!("indices for {n} poses")));
        }
        if !is_finite(&edge.measurement) {
            return Err(Error::invalid(context(), "measurement not finite"));
        }
        let info = &edge.information;
        let scale = info.abs().max().max(1.0);
        if !info.iter().all(|v| v.is_finite())
            || (info - info.transpose()).abs().max() > 1e-9 * scale
        {
            return Err(Error::invalid(
                context(),
                "information matrix not finite and symmetric",
            ));
        }
        let smallest = info.symmetric_eigenvalues().min();
        if smallest < -1e-9 * scale {
            return Err(Error::invalid(
                context(),
                format!("information matrix not positive semi-definite (eigenvalue {smallest})"),
            ));
        }
        Ok(())
    }
}

/// Whether every entry of the pose is finite.
fn is_finite(pose: &Iso3) -> bool {
    pose.translation.vector.iter().all(|v| v.is_finite())
        && pose.rotation.coords.iter().all(|v| v.is_finite())
}
