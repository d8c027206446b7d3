//! What a SLAM run leaves in its folder: both trajectories in the dataset's camera frame
//! (KITTI format), the pose graph as g2o, the accepted loops as JSON, and the ATE of both
//! trajectories against the ground truth; and the JSON writer of both commands' metrics.

use super::ground_truth::{GroundTruth, write_trajectory};
use anyhow::Context;
use semeval::ate::AteReport;
use semreg::SlamResult;
use semreg::math::Iso3;
use serde::Serialize;
use serde_json::json;
use std::path::Path;

/// The ATE of a run's two trajectories and the ground-truth distance of its loops (`None`
/// without ground truth).
#[derive(Clone, Debug)]
pub struct SlamAte {
    /// Of the odometry.
    pub odometry: Option<AteReport>,
    /// Of the loop-closed trajectory.
    pub optimized: Option<AteReport>,
    /// Per accepted loop, the distance of its two frames' ground-truth positions (metres).
    pub loop_distances: Option<Vec<f64>>,
}

impl SlamAte {
    /// Accepted loops whose frames are more than `limit` metres apart in the ground truth
    /// (0 without ground truth).
    pub fn false_loops(&self, limit: f64) -> usize {
        self.loop_distances
            .as_ref()
            .map_or(0, |d| d.iter().filter(|&&d| d > limit).count())
    }
}

/// Writes `odometry.txt`, `optimized.txt`, `graph.g2o` and `loops.json` of `result` into
/// `dir` (each atomically) and scores both trajectories against `truth`.
///
/// # Errors
/// A file that cannot be written; an ATE that cannot be computed.
pub fn write_slam_result(
    dir: &Path,
    result: &SlamResult,
    truth: &GroundTruth,
) -> anyhow::Result<SlamAte> {
    let odometry = truth.to_camera_frame(&result.odometry);
    let optimized = truth.to_camera_frame(&result.optimized);
    write_trajectory(&dir.join("odometry.txt"), &odometry)?;
    write_trajectory(&dir.join("optimized.txt"), &optimized)?;
    semreg::g2o::write_g2o(&dir.join("graph.g2o"), &result.graph)?;
    let loop_distances = truth.camera.as_ref().map(|camera| {
        let position = |frame: usize| {
            let k = result.frames.iter().position(|&f| f == frame)?;
            Some(camera.get(k)?.translation.vector)
        };
        result
            .loops
            .iter()
            .map(
                |l| match (position(l.query_frame), position(l.match_frame)) {
                    (Some(a), Some(b)) => (a - b).norm(),
                    _ => f64::INFINITY,
                },
            )
            .collect::<Vec<f64>>()
    });
    let loops: Vec<_> = result
        .loops
        .iter()
        .enumerate()
        .map(|(k, l)| {
            json!({
                "query": l.query_frame,
                "match": l.match_frame,
                "score": l.score,
                "fitness": l.fitness,
                "relative_pose": pose_json(&l.relative),
                "final_weight": result.loop_weights.get(k),
                "truth_distance_m": loop_distances.as_ref().and_then(|d| d.get(k)),
            })
        })
        .collect();
    write_json(&dir.join("loops.json"), &json!({ "loops": loops }))?;
    Ok(SlamAte {
        odometry: truth.ate(&odometry)?,
        optimized: truth.ate(&optimized)?,
        loop_distances,
    })
}

/// A pose as `{"translation": [x, y, z], "quaternion": [x, y, z, w]}`.
fn pose_json(pose: &Iso3) -> serde_json::Value {
    let t = pose.translation.vector;
    let q = pose.rotation.quaternion();
    json!({ "translation": [t.x, t.y, t.z], "quaternion": [q.i, q.j, q.k, q.w] })
}

/// Writes `value` as pretty JSON to `path` (atomically).
///
/// # Errors
/// The value cannot be serialised; the file cannot be written.
pub fn write_json(path: &Path, value: &impl Serialize) -> anyhow::Result<()> {
    semgraph::write_atomic(path, serde_json::to_string_pretty(value)?.as_bytes())
        .with_context(|| format!("writing {}", path.display()))
}
