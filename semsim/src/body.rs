//! The sensor's pose as a function of time: the trajectory's poses interpolated between
//! frames, with the body motion of the car it rides on (pitch under acceleration and
//! braking, roll in corners, road vibration).

use crate::noise::{mix, value_noise};
use crate::trajectory::Trajectory;
use nalgebra::{Translation3, UnitQuaternion, Vector3};
use semgraph::math::Iso3;
use serde::{Deserialize, Serialize};

/// KITTI records 10 scans a second.
pub const FRAME_RATE: f32 = 10.0;

/// Pitch and roll of the body, and road vibration.
///
/// Pitch and roll follow the accelerations of the trajectory (smoothed over half a second,
/// about the body's response time). KITTI's poses come from its GPS/IMU and already carry
/// the car's measured attitude, so for them only the vibration is added.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BodyMotion {
    /// Whether the body moves; off: the sensor rides the trajectory rigidly.
    pub enabled: bool,
    /// Nose-down pitch per m/s^2 of braking (degrees). Assumed: 0.2 (2 deg/g), within the
    /// 1-3 deg/g of dive common for passenger cars.
    pub pitch_per_acceleration: f32,
    /// Outward roll per m/s^2 of cornering (degrees). Assumed: 0.4 (about 4 deg/g), within
    /// the 3-7 deg/g of roll gradient common for passenger cars (Gillespie 1992,
    /// Fundamentals of Vehicle Dynamics).
    pub roll_per_acceleration: f32,
    /// Amplitude of the road-induced pitch and roll at 10 m/s (degrees), growing with speed.
    /// Assumed: 0.1.
    pub vibration_deg: f32,
    /// Amplitude of the road-induced heave at 10 m/s (metres). Assumed: 0.005.
    pub vibration_heave: f32,
    /// Frequency of the vibration (Hz): 1.2, the sprung mass's natural frequency of
    /// passenger cars (1-1.5 Hz, Gillespie 1992).
    pub vibration_hz: f32,
}

impl Default for BodyMotion {
    fn default() -> Self {
        BodyMotion {
            enabled: true,
            pitch_per_acceleration: 0.2,
            roll_per_acceleration: 0.4,
            vibration_deg: 0.1,
            vibration_heave: 0.005,
            vibration_hz: 1.2,
        }
    }
}

/// The sensor's pose at any time of a sequence.
#[derive(Clone, Debug)]
pub struct SensorPath {
    /// LiDAR poses of the trajectory, one per frame.
    poses: Vec<Iso3>,
    /// Pitch and roll (radians) from accelerations, per frame.
    attitude: Vec<[f64; 2]>,
    /// Speed (m/s) per frame.
    speed: Vec<f64>,
    body: BodyMotion,
    seed: u64,
}

impl SensorPath {
    /// The path of the sensor along `trajectory` (poses at [`FRAME_RATE`]) on a body moving
    /// as `body`; `seed` drives the vibration.
    pub fn new(trajectory: &Trajectory, body: &BodyMotion, seed: u64) -> SensorPath {
        let poses = trajectory.lidar_poses();
        let n = poses.len();
        let dt = 1.0 / f64::from(FRAME_RATE);
        let at = |k: usize| poses[k.min(n.saturating_sub(1))].translation.vector;
        let mut speed = vec![0.0; n];
        let mut accel = vec![Vector3::zeros(); n];
        for k in 0..n {
            let (a, b) = (k.saturating_sub(1), (k + 1).min(n - 1));
            if b > a {
                speed[k] = (at(b) - at(a)).norm() / ((b - a) as f64 * dt);
            }
            if k > 0 && k + 1 < n {
                accel[k] = (at(k + 1) - 2.0 * at(k) + at(k - 1)) / (dt * dt);
            }
        }
        let derived = body.enabled && !trajectory.measured_attitude;
        let attitude = (0..n)
            .map(|k| {
                if !derived {
                    return [0.0, 0.0];
                }
                // Mean acceleration over +-0.25 s, in the car's frame.
                let (lo, hi) = (k.saturating_sub(2), (k + 2).min(n - 1));
                let mean = (lo..=hi).map(|j| accel[j]).sum::<Vector3<f64>>() / (hi - lo + 1) as f64;
                let r = poses[k].rotation;
                let along = mean.dot(&(r * Vector3::x()));
                let across = mean.dot(&(r * Vector3::y()));
                [
                    -f64::from(body.pitch_per_acceleration).to_radians() * along,
                    f64::from(body.roll_per_acceleration).to_radians() * across,
                ]
            })
            .collect();
        SensorPath {
            poses,
            attitude,
            speed,
            body: body.clone(),
            seed,
        }
    }

    /// Number of frames.
    pub fn len(&self) -> usize {
        self.poses.len()
    }

    /// Whether there are no frames.
    pub fn is_empty(&self) -> bool {
        self.poses.is_empty()
    }

    /// The time (seconds) of frame `frame`.
    pub fn frame_time(frame: usize) -> f64 {
        frame as f64 / f64::from(FRAME_RATE)
    }

    /// The LiDAR pose (LiDAR frame to world) at `time` seconds: the trajectory interpolated
    /// (extrapolated before the first and after the last frame), then the body's attitude.
    pub fn pose_at(&self, time: f64) -> Iso3 {
        let n = self.poses.len();
        if n == 0 {
            return Iso3::identity();
        }
        if n == 1 {
            return self.poses[0];
        }
        let u = time * f64::from(FRAME_RATE);
        let k = (u.floor().max(0.0) as usize).min(n - 2);
        let alpha = u - k as f64;
        let (a, b) = (&self.poses[k], &self.poses[k + 1]);
        let translation = a.translation.vector.lerp(&b.translation.vector, alpha);
        let step = a.rotation.inverse() * b.rotation;
        let rotation = a.rotation * step.powf(alpha);
        let path = Iso3::from_parts(Translation3::from(translation), rotation);
        if !self.body.enabled {
            return path;
        }
        let mix_attitude = |i: usize| {
            let (p, q) = (self.attitude[k][i], self.attitude[k + 1][i]);
            p + (q - p) * alpha.clamp(0.0, 1.0)
        };
        let speed = self.speed[k] + (self.speed[k + 1] - self.speed[k]) * alpha.clamp(0.0, 1.0);
        let shake = |axis: u64| {
            let s = (time * f64::from(self.body.vibration_hz)) as f32;
            2.0 * (value_noise(mix(self.seed ^ 0xb0d7), axis, s, 0.0, 1.0) - 0.5)
        };
        let scale = speed / 10.0;
        let vib = f64::from(self.body.vibration_deg).to_radians() * scale;
        let pitch = mix_attitude(0) + vib * f64::from(shake(1));
        let roll = mix_attitude(1) + vib * f64::from(shake(2));
        let heave = f64::from(self.body.vibration_heave) * scale * f64::from(shake(3));
        let body = Iso3::from_parts(
            Translation3::new(0.0, 0.0, heave),
            UnitQuaternion::from_euler_angles(roll, pitch, 0.0),
        );
        path * body
    }

    /// The LiDAR pose at frame `frame`'s timestamp.
    pub fn frame_pose(&self, frame: usize) -> Iso3 {
        self.pose_at(Self::frame_time(frame))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pitch_deg(p: &Iso3) -> f64 {
        let f = p.rotation * Vector3::x();
        (-f.z).asin().to_degrees()
    }

    #[test]
    fn braking_pitches_the_nose_down_and_interpolation_is_linear() {
        let still = BodyMotion {
            vibration_deg: 0.0,
            vibration_heave: 0.0,
            ..BodyMotion::default()
        };
        // 10 m/s, braking at 2 m/s^2 from t = 2 s.
        let t = Trajectory::straight(60, |t| {
            if t < 2.0 {
                10.0
            } else {
                10.0 - 2.0 * (t - 2.0)
            }
        });
        let path = SensorPath::new(&t, &still, 0);
        assert!(pitch_deg(&path.frame_pose(10)).abs() < 1e-6);
        let braking = pitch_deg(&path.frame_pose(35));
        assert!((braking - 0.4).abs() < 0.05, "{braking}");
        // Halfway between frames 5 and 6: halfway in position.
        let mid = path.pose_at(0.55).translation.vector.x;
        let (a, b) = (
            path.frame_pose(5).translation.vector.x,
            path.frame_pose(6).translation.vector.x,
        );
        assert!((mid - 0.5 * (a + b)).abs() < 1e-9);
        // Measured attitude: nothing derived.
        let measured = Trajectory {
            measured_attitude: true,
            ..t
        };
        let path = SensorPath::new(&measured, &still, 0);
        assert!(pitch_deg(&path.frame_pose(35)).abs() < 1e-9);
    }

    #[test]
    fn vibration_is_small_seeded_and_smooth() {
        let t = Trajectory::straight(100, |_| 10.0);
        let body = BodyMotion::default();
        let (a, b) = (SensorPath::new(&t, &body, 1), SensorPath::new(&t, &body, 2));
        let pitches: Vec<f64> = (0..400)
            .map(|k| pitch_deg(&a.pose_at(k as f64 * 0.02)))
            .collect();
        assert!(pitches.iter().all(|p| p.abs() <= 0.1 + 1e-9));
        assert!(pitches.iter().any(|p| p.abs() > 0.02));
        assert!(pitches.windows(2).all(|w| (w[1] - w[0]).abs() < 0.02));
        assert_ne!(pitch_deg(&b.pose_at(1.0)), pitch_deg(&a.pose_at(1.0)));
    }
}
