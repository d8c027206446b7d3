//! A generated drive through a street grid: the route's centre line with rounded corners,
//! the lane the car keeps, its speed profile, and poses at 10 Hz.

use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use semgraph::math::Iso3;

/// Junctions of the route, as (column, row) of a 3 x 3 grid: round the outside
/// counter-clockwise, north through the middle, east and south (against the first lap),
/// west through the middle (crossing the first middle street), then south and east along
/// the first lap's streets again.
pub(super) const GRID_ROUTE: [[u8; 2]; 13] = [
    [0, 0],
    [2, 0],
    [2, 2],
    [0, 2],
    [0, 0],
    [1, 0],
    [1, 2],
    [2, 2],
    [2, 1],
    [0, 1],
    [0, 0],
    [2, 0],
    [2, 1],
];

/// Corner radius of the street centre lines (metres).
const CORNER_RADIUS: f64 = 10.0;
/// Distance of the car's path right of the centre line (metres): residential carriageways
/// of 5-6.5 m (RASt 06), the car in the middle of its half.
const LANE_OFFSET: f64 = 1.25;
/// Cruising speed (m/s).
const CRUISE: f64 = 8.0;
/// Lateral acceleration the driver allows in corners (m/s^2).
const LATERAL: f64 = 2.0;
/// Braking and acceleration (m/s^2).
const LONGITUDINAL: f64 = 1.5;
/// Spacing of the dense samples of the path (metres).
const DENSE: f64 = 0.05;
/// Poses per second.
const RATE: f64 = 10.0;

fn sub(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] - b[0], a[1] - b[1]]
}

fn unit(v: [f64; 2]) -> [f64; 2] {
    let l = v[0].hypot(v[1]).max(1e-12);
    [v[0] / l, v[1] / l]
}

/// Points every `DENSE` metres from `a` to `b`, `a` excluded.
fn line(a: [f64; 2], b: [f64; 2], out: &mut Vec<[f64; 2]>) {
    let d = sub(b, a);
    let n = (d[0].hypot(d[1]) / DENSE).ceil().max(1.0) as usize;
    out.extend((1..=n).map(|k| {
        let t = k as f64 / n as f64;
        [a[0] + t * d[0], a[1] + t * d[1]]
    }));
}

/// The centre line through `nodes` (metres), corners rounded with `CORNER_RADIUS` arcs,
/// sampled densely.
fn centre_line(nodes: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let mut out = vec![nodes[0]];
    let mut from = nodes[0];
    for w in nodes.windows(3) {
        let (u, v) = (unit(sub(w[1], w[0])), unit(sub(w[2], w[1])));
        let cross = u[0] * v[1] - u[1] * v[0];
        let dot = u[0] * v[0] + u[1] * v[1];
        if cross.abs() < 1e-9 && dot > 0.0 {
            continue; // straight through the junction
        }
        let turn = cross.atan2(dot);
        let cut = CORNER_RADIUS * (turn.abs() * 0.5).tan();
        let enter = [w[1][0] - cut * u[0], w[1][1] - cut * u[1]];
        line(from, enter, &mut out);
        let left = [-u[1], u[0]];
        let side = turn.signum();
        let centre = [
            enter[0] + side * CORNER_RADIUS * left[0],
            enter[1] + side * CORNER_RADIUS * left[1],
        ];
        let a0 = (enter[1] - centre[1]).atan2(enter[0] - centre[0]);
        let steps = (turn.abs() * CORNER_RADIUS / DENSE).ceil().max(1.0) as usize;
        out.extend((1..=steps).map(|k| {
            let a = a0 + turn * k as f64 / steps as f64;
            [
                centre[0] + CORNER_RADIUS * a.cos(),
                centre[1] + CORNER_RADIUS * a.sin(),
            ]
        }));
        from = [w[1][0] + cut * v[0], w[1][1] + cut * v[1]];
    }
    line(from, nodes[nodes.len() - 1], &mut out);
    out
}

/// The path `LANE_OFFSET` right of a densely sampled centre line.
fn lane(centre: &[[f64; 2]]) -> Vec<[f64; 2]> {
    (0..centre.len())
        .map(|i| {
            let (a, b) = (
                centre[i.saturating_sub(1)],
                centre[(i + 1).min(centre.len() - 1)],
            );
            let t = unit(sub(b, a));
            [
                centre[i][0] + LANE_OFFSET * t[1],
                centre[i][1] - LANE_OFFSET * t[0],
            ]
        })
        .collect()
}

/// Gentle hills (metres).
fn hill(p: [f64; 2]) -> f64 {
    1.5 * (p[0] / 70.0).sin() + 1.0 * (p[1] / 45.0).cos()
}

/// LiDAR poses at `RATE` of the drive along the junctions `route` of a grid of blocks
/// `block` (x, y) metres, relative to the first pose.
pub(super) fn drive(route: &[[u8; 2]], block: [f64; 2]) -> Vec<Iso3> {
    let nodes: Vec<[f64; 2]> = route
        .iter()
        .map(|n| [f64::from(n[0]) * block[0], f64::from(n[1]) * block[1]])
        .collect();
    let path = lane(&centre_line(&nodes));
    let m = path.len();
    // Arc length and heading of each sample.
    let mut arc = vec![0.0; m];
    for i in 1..m {
        let d = sub(path[i], path[i - 1]);
        arc[i] = arc[i - 1] + d[0].hypot(d[1]);
    }
    let heading = |i: usize| {
        let (a, b) = (path[i.saturating_sub(1)], path[(i + 1).min(m - 1)]);
        (b[1] - a[1]).atan2(b[0] - a[0])
    };
    // Speed limit from curvature over +-1 m, then bounded braking and acceleration.
    let span = (1.0 / DENSE) as usize;
    let mut speed: Vec<f64> = (0..m)
        .map(|i| {
            let (a, b) = (i.saturating_sub(span), (i + span).min(m - 1));
            let mut turn = heading(b) - heading(a);
            turn = (turn + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
                - std::f64::consts::PI;
            let curvature = turn.abs() / (arc[b] - arc[a]).max(1e-9);
            CRUISE.min((LATERAL / curvature.max(1e-9)).sqrt())
        })
        .collect();
    for i in 1..m {
        let ds = arc[i] - arc[i - 1];
        speed[i] = speed[i].min((speed[i - 1].powi(2) + 2.0 * LONGITUDINAL * ds).sqrt());
    }
    for i in (0..m - 1).rev() {
        let ds = arc[i + 1] - arc[i];
        speed[i] = speed[i].min((speed[i + 1].powi(2) + 2.0 * LONGITUDINAL * ds).sqrt());
    }
    // Time at each sample, then one pose every 1 / RATE seconds.
    let mut time = vec![0.0; m];
    for i in 1..m {
        time[i] = time[i - 1] + (arc[i] - arc[i - 1]) * 2.0 / (speed[i] + speed[i - 1]);
    }
    let frames = (time[m - 1] * RATE).floor() as usize + 1;
    let mut poses = Vec::with_capacity(frames);
    let mut i = 0;
    for k in 0..frames {
        let t = k as f64 / RATE;
        while i + 2 < m && time[i + 1] < t {
            i += 1;
        }
        let f = ((t - time[i]) / (time[i + 1] - time[i]).max(1e-12)).clamp(0.0, 1.0);
        let p = [
            path[i][0] + f * (path[i + 1][0] - path[i][0]),
            path[i][1] + f * (path[i + 1][1] - path[i][1]),
        ];
        let yaw = heading(i);
        let (c, s) = (yaw.cos(), yaw.sin());
        let ahead = [p[0] + c, p[1] + s];
        let pitch = -(hill(ahead) - hill(p)).atan();
        poses.push(Isometry3::from_parts(
            Translation3::new(p[0], p[1], hill(p)),
            UnitQuaternion::from_euler_angles(0.0, pitch, yaw),
        ));
    }
    let first_inv = poses[0].inverse();
    poses.iter().map(|p| first_inv * p).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_centre_line_turns_on_arcs_and_the_lane_keeps_right() {
        let c = centre_line(&[[0.0, 0.0], [100.0, 0.0], [100.0, 50.0]]);
        let length: f64 = c
            .windows(2)
            .map(|w| sub(w[1], w[0]))
            .map(|d| d[0].hypot(d[1]))
            .sum();
        // Two straights shortened by 10 m each, and a quarter circle of 10 m.
        let expected = 90.0 + 40.0 + std::f64::consts::FRAC_PI_2 * 10.0;
        assert!((length - expected).abs() < 0.05, "{length} vs {expected}");
        let l = lane(&c);
        // Driving east, right is south.
        assert!((l[100][1] + LANE_OFFSET).abs() < 1e-9);
        // Driving north after the left turn, right is east.
        assert!((l[l.len() - 1][0] - 100.0 - LANE_OFFSET).abs() < 1e-9);
    }
}
