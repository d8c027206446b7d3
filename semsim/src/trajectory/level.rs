//! Levelling a measured trajectory: one height per place where the drive passes twice.
//!
//! KITTI's ground truth comes from GPS/INS, whose height drifts between two visits of one
//! place: at frames within 3 m in the plane and more than 50 m of driving apart, the median
//! height difference is 0.4 m on 00, 1.7 m on 02, 2.6 m on 08 and 3.2 m on 09. The ground
//! cannot be at two heights, but a world laid along those poses puts it there: the two
//! visits see the same street with a step of metres in its ground. The levelled heights
//! `h` keep each step's climb as recorded, as closely as the ties allow, and put the two
//! visits of a place at one height. They minimise, with `z` the recorded heights,
//!
//! ```text
//! Σ steps k   ((h[k+1] - h[k]) - (z[k+1] - z[k]))² / σ_step(d_k)²
//! + Σ ties    (h[i] - h_path(j, f))² / σ_tie(d)²  +  (h[0] - z[0])²
//! ```
//!
//! `d_k` the step's length in the plane. A tie joins each frame `i` to the nearest point,
//! within [`TIE_RADIUS`] in the plane (`d`), of the path driven at least [`TIE_PATH_GAP`]
//! before it: the point `f` of the way from frame `j` to `j + 1`, at height
//! `h_path(j, f) = (1 - f) h[j] + f h[j + 1]`. The normal equations are solved by conjugate
//! gradients. A drive that never comes back is returned unchanged.

use nalgebra::Vector3;
use semgraph::math::Iso3;

/// Frames this close in the plane (metres) are tied: both lanes of a street.
pub(crate) const TIE_RADIUS: f64 = 6.0;

/// A tie joins frames at least this much driving apart (metres): a revisit, not the next
/// stretch of the same pass.
pub(crate) const TIE_PATH_GAP: f64 = 50.0;

/// The standard deviation of a step's climb (metres) for a step of `length` metres: 2 mm
/// plus 1% of its length (what GPS/INS height drift allows between frames).
fn step_sigma(length: f64) -> f64 {
    0.002 + 0.01 * length
}

/// The standard deviation of a tie (metres) between frames `distance` metres apart in the
/// plane: 5 cm plus a 2% grade across the street.
fn tie_sigma(distance: f64) -> f64 {
    0.05 + 0.02 * distance
}

/// A tie between two visits of one place: frame `later` to the point `fraction` of the way
/// from frame `earlier` to the next, `distance` metres away in the plane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Tie {
    pub later: usize,
    pub earlier: usize,
    pub fraction: f64,
    pub distance: f64,
}

impl Tie {
    /// The tie's residual, `h[later]` less the earlier path's height at the tied point.
    fn residual(&self, h: &[f64]) -> f64 {
        let f = self.fraction;
        h[self.later] - (1.0 - f) * h[self.earlier] - f * h[self.earlier + 1]
    }

    /// The frames the residual depends on, with its derivative by each.
    fn terms(&self) -> [(usize, f64); 3] {
        let f = self.fraction;
        [
            (self.later, 1.0),
            (self.earlier, -(1.0 - f)),
            (self.earlier + 1, -f),
        ]
    }
}

/// The ties of a trajectory's LiDAR positions (z up): each frame to the nearest point in
/// the plane, within [`TIE_RADIUS`], of the path driven [`TIE_PATH_GAP`] or more before it
/// (a crossing street is tied where it crosses, the same street where the frame is).
pub(crate) fn ties(positions: &[Vector3<f64>]) -> Vec<Tie> {
    let mut arc = Vec::with_capacity(positions.len());
    let mut driven = 0.0;
    for (k, p) in positions.iter().enumerate() {
        if k > 0 {
            driven += planar_distance(p, &positions[k - 1]);
        }
        arc.push(driven);
    }
    let mut out = Vec::new();
    for (later, p) in positions.iter().enumerate() {
        // Segments from frames [0, end) end the gap or more of driving before `later`.
        let end = arc[1..].partition_point(|&s| s <= arc[later] - TIE_PATH_GAP);
        let nearest = (0..end)
            .map(|k| {
                let (fraction, distance) = nearest_on_segment(p, &positions[k], &positions[k + 1]);
                Tie {
                    later,
                    earlier: k,
                    fraction,
                    distance,
                }
            })
            .min_by(|a, b| a.distance.total_cmp(&b.distance));
        // Where the nearest point is an end of that path (its first frame, or the last
        // before the gap), the frame's own place lies beyond it: no tie.
        let at_an_end = |t: &Tie| {
            (t.earlier == 0 && t.fraction == 0.0) || (t.earlier + 1 == end && t.fraction == 1.0)
        };
        if let Some(tie) = nearest.filter(|t| t.distance <= TIE_RADIUS && !at_an_end(t)) {
            out.push(tie);
        }
    }
    out
}

/// The point of segment `a`-`b` nearest to `p` in the plane: its fraction of the way from
/// `a`, and its distance.
fn nearest_on_segment(p: &Vector3<f64>, a: &Vector3<f64>, b: &Vector3<f64>) -> (f64, f64) {
    let (dx, dy) = (b.x - a.x, b.y - a.y);
    let length2 = dx * dx + dy * dy;
    let f = if length2 > 0.0 {
        (((p.x - a.x) * dx + (p.y - a.y) * dy) / length2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let (x, y) = (a.x + f * dx, a.y + f * dy);
    (f, (p.x - x).hypot(p.y - y))
}

/// The distance between two positions in the plane (x, y).
fn planar_distance(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    (a.x - b.x).hypot(a.y - b.y)
}

/// `lidar_poses` (z up) with their heights levelled (see the module's documentation), and
/// the number of ties; the poses unchanged when there is none.
pub(crate) fn level(lidar_poses: &[Iso3]) -> (Vec<Iso3>, usize) {
    let positions: Vec<Vector3<f64>> = lidar_poses.iter().map(|p| p.translation.vector).collect();
    let ties = ties(&positions);
    if ties.is_empty() {
        return (lidar_poses.to_vec(), 0);
    }
    let system = Normal::new(&positions, &ties);
    let heights = system.solve(positions.iter().map(|p| p.z).collect());
    let levelled = lidar_poses
        .iter()
        .zip(heights)
        .map(|(pose, h)| {
            let mut pose = *pose;
            pose.translation.vector.z = h;
            pose
        })
        .collect();
    (levelled, ties.len())
}

/// The normal equations `A h = b` of the levelling's least squares.
struct Normal<'a> {
    /// Each step's weight, `1 / σ_step²`.
    step_weights: Vec<f64>,
    /// Each tie with its weight, `1 / σ_tie²`.
    ties: Vec<(&'a Tie, f64)>,
    /// The right-hand side.
    b: Vec<f64>,
    /// The diagonal of `A` (the preconditioner).
    diagonal: Vec<f64>,
}

impl<'a> Normal<'a> {
    fn new(positions: &[Vector3<f64>], ties: &'a [Tie]) -> Normal<'a> {
        let n = positions.len();
        let step_weights: Vec<f64> = positions
            .windows(2)
            .map(|w| step_sigma(planar_distance(&w[0], &w[1])).powi(-2))
            .collect();
        let ties: Vec<(&Tie, f64)> = ties
            .iter()
            .map(|t| (t, tie_sigma(t.distance).powi(-2)))
            .collect();
        let mut b = vec![0.0; n];
        let mut diagonal = vec![0.0; n];
        b[0] = positions[0].z;
        diagonal[0] = 1.0;
        for (k, w) in step_weights.iter().enumerate() {
            let climb = w * (positions[k + 1].z - positions[k].z);
            b[k + 1] += climb;
            b[k] -= climb;
            diagonal[k] += w;
            diagonal[k + 1] += w;
        }
        for (t, w) in &ties {
            for (k, d) in t.terms() {
                diagonal[k] += w * d * d;
            }
        }
        Normal {
            step_weights,
            ties,
            b,
            diagonal,
        }
    }

    /// `A h`.
    fn apply(&self, h: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; h.len()];
        out[0] = h[0];
        for (k, w) in self.step_weights.iter().enumerate() {
            let d = w * (h[k + 1] - h[k]);
            out[k + 1] += d;
            out[k] -= d;
        }
        for (t, w) in &self.ties {
            let r = w * t.residual(h);
            for (k, d) in t.terms() {
                out[k] += r * d;
            }
        }
        out
    }

    /// Conjugate gradients preconditioned by the diagonal, from `h` (the recorded
    /// heights), to a residual a 10⁻¹⁰ of `b`'s.
    fn solve(&self, mut h: Vec<f64>) -> Vec<f64> {
        let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
        let tolerance = 1e-10 * dot(&self.b, &self.b).sqrt();
        let mut r: Vec<f64> = self
            .b
            .iter()
            .zip(self.apply(&h))
            .map(|(b, a)| b - a)
            .collect();
        let mut z: Vec<f64> = r.iter().zip(&self.diagonal).map(|(r, d)| r / d).collect();
        let mut p = z.clone();
        let mut rz = dot(&r, &z);
        for _ in 0..10 * h.len() {
            if dot(&r, &r).sqrt() <= tolerance {
                break;
            }
            let ap = self.apply(&p);
            let alpha = rz / dot(&p, &ap);
            for k in 0..h.len() {
                h[k] += alpha * p[k];
                r[k] -= alpha * ap[k];
                z[k] = r[k] / self.diagonal[k];
            }
            let rz_next = dot(&r, &z);
            let beta = rz_next / rz;
            rz = rz_next;
            for (p, z) in p.iter_mut().zip(&z) {
                *p = z + beta * *p;
            }
        }
        h
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A place on a 100 m square, `u` metres round it from a corner.
    fn on_square(u: usize) -> (f64, f64) {
        let s = (u % 400) as f64;
        match (u % 400) / 100 {
            0 => (s, 0.0),
            1 => (100.0, s - 100.0),
            2 => (300.0 - s, 100.0),
            _ => (0.0, 400.0 - s),
        }
    }

    /// A 2 m hill round the square, `u` metres from its corner.
    fn hill(u: usize) -> f64 {
        2.0 * (std::f64::consts::TAU * (u % 400) as f64 / 400.0).sin()
    }

    /// A drive twice round the square from the middle of a side, 1 m a frame, frame k at
    /// `height(u, k)` metres, u its place round the square.
    fn square_twice(height: impl Fn(usize, usize) -> f64) -> Vec<Iso3> {
        (0..800)
            .map(|k| {
                let u = k + 50;
                let (x, y) = on_square(u);
                Iso3::translation(x, y, height(u, k))
            })
            .collect()
    }

    fn heights(poses: &[Iso3]) -> Vec<f64> {
        poses.iter().map(|p| p.translation.vector.z).collect()
    }

    #[test]
    fn two_visits_of_a_place_get_one_height_and_the_climb_is_kept_elsewhere() {
        // The hill, and a recorded height that drifts by 3 m over the drive.
        let drifted = square_twice(|u, k| hill(u) + 3.0 * k as f64 / 800.0);
        let (levelled, ties) = level(&drifted);
        assert!(ties >= 380, "{ties} ties");
        let (before, after) = (heights(&drifted), heights(&levelled));
        // The second lap was recorded 1.5 m higher; levelled, it lies on the first, to a
        // millimetre but near the drive's two ends, where fewer ties hold it.
        for k in 400..800 {
            assert!((before[k] - before[k - 400] - 1.5).abs() < 1e-9);
            let gap = (after[k] - after[k - 400]).abs();
            let tolerance = if (410..790).contains(&k) { 0.001 } else { 0.03 };
            assert!(gap < tolerance, "frame {k}: {gap} m");
        }
        // The hill is still there: the first lap climbs as recorded, less the drift spread.
        let climb = |h: &[f64]| h[100] - h[0];
        assert!((climb(&after) - climb(&before)).abs() < 0.4);
        // The drift goes into the steps, gently: under 1% of grade added anywhere.
        let added = after.windows(2).zip(before.windows(2));
        let worst = added
            .map(|(a, b)| ((a[1] - a[0]) - (b[1] - b[0])).abs())
            .fold(0.0, f64::max);
        assert!(worst < 0.01, "{worst} m added to a 1 m step");
    }

    #[test]
    fn a_drive_that_never_comes_back_is_unchanged() {
        let poses: Vec<Iso3> = (0..300)
            .map(|k| Iso3::translation(k as f64, 0.0, 0.01 * k as f64))
            .collect();
        assert_eq!(level(&poses), (poses.clone(), 0));
    }

    #[test]
    fn a_consistent_drive_is_left_as_it_is() {
        let consistent = square_twice(|u, _| hill(u));
        let (levelled, _) = level(&consistent);
        let moved = heights(&levelled)
            .iter()
            .zip(heights(&consistent))
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(moved < 1e-3, "{moved} m");
    }

    #[test]
    fn frames_of_one_pass_are_not_ties() {
        // Stopping for a while, then driving on: near frames, but no driving between them.
        let poses: Vec<Iso3> = (0..300)
            .map(|k| Iso3::translation((k as f64 - 100.0).max(0.0) * 0.5, 0.0, 0.0))
            .collect();
        let positions: Vec<_> = poses.iter().map(|p| p.translation.vector).collect();
        assert!(ties(&positions).is_empty());
    }
}
