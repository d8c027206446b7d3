//! The LiDAR sensor model: beam elevations, azimuth resolution, range, noise and dropouts,
//! and the sensor's phenomena (motion distortion, signal-driven ray drop and noise,
//! physical remission).

use crate::returns::{RayDrop, Remission};
use crate::sweep::MotionDistortion;
use crate::{Error, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// A spinning multi-beam LiDAR.
///
/// Rays are cast for every beam at `azimuth_steps` equally spaced azimuths per revolution,
/// in the sensor frame (x forward, y left, z up, as KITTI's Velodyne frame).
///
/// ```
/// let hdl = semsim::LidarConfig::hdl64();
/// assert_eq!(hdl.elevations_deg.len(), 64);
/// assert!((hdl.elevations_deg[0] - 2.0).abs() < 1e-6);
/// assert!((hdl.elevations_deg[63] + 24.8).abs() < 1e-4);
/// assert!(hdl.validate().is_ok());
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LidarConfig {
    /// Sensor name, e.g. `hdl64`.
    pub name: String,
    /// Elevation of each beam in degrees, top beam first.
    pub elevations_deg: Vec<f32>,
    /// Azimuth samples per revolution (HDL-64E at 10 Hz: about 2083, a 0.1728 degree step).
    pub azimuth_steps: usize,
    /// Returns beyond this range (metres) are lost.
    pub max_range: f32,
    /// Returns closer than this (metres) are dropped (the sensor's blind zone).
    pub min_range: f32,
    /// Standard deviation of the range noise (metres); HDL-64E datasheet: below 2 cm.
    pub range_noise: f32,
    /// Probability that a return is dropped, whatever its signal.
    pub dropout: f32,
    /// With ray drop off: extra dropout probability reached at `max_range`, growing
    /// linearly with range.
    pub far_dropout: f32,
    /// Height of the sensor above the ground (metres); KITTI's Velodyne is at 1.73 m.
    pub mount_height: f32,
    /// Columns cast at their own time along the trajectory.
    #[serde(default)]
    pub motion_distortion: MotionDistortion,
    /// Drop and range noise that follow the signal.
    #[serde(default)]
    pub ray_drop: RayDrop,
    /// Remission from reflectance, incidence and range.
    #[serde(default)]
    pub remission: Remission,
}

impl Default for LidarConfig {
    fn default() -> Self {
        LidarConfig::hdl64()
    }
}

/// `n` elevations from `top` to `bottom` degrees, evenly spaced.
fn linspace(top: f32, bottom: f32, n: usize) -> Vec<f32> {
    if n == 1 {
        return vec![top];
    }
    (0..n)
        .map(|i| top + (bottom - top) * i as f32 / (n - 1) as f32)
        .collect()
}

impl LidarConfig {
    /// Velodyne HDL-64E as on the KITTI car: 64 beams from +2 to -24.8 degrees (upper block
    /// of 32 at about 1/3 degree, lower block of 32 at about 1/2 degree), 0.1728 degree
    /// azimuth step (10 Hz), 120 m range.
    pub fn hdl64() -> LidarConfig {
        let mut elevations = linspace(2.0, -8.33, 32);
        elevations.extend(linspace(-8.83, -24.8, 32));
        LidarConfig {
            name: "hdl64".into(),
            elevations_deg: elevations,
            azimuth_steps: 2083,
            max_range: 120.0,
            min_range: 2.5,
            range_noise: 0.02,
            dropout: 0.01,
            far_dropout: 0.25,
            mount_height: 1.73,
            motion_distortion: MotionDistortion::default(),
            ray_drop: RayDrop::default(),
            remission: Remission::default(),
        }
    }

    /// Velodyne HDL-32E: 32 beams from +10.67 to -30.67 degrees, 0.16 degree step, 100 m.
    pub fn hdl32() -> LidarConfig {
        LidarConfig {
            name: "hdl32".into(),
            elevations_deg: linspace(10.67, -30.67, 32),
            azimuth_steps: 2250,
            max_range: 100.0,
            min_range: 1.0,
            range_noise: 0.02,
            ..LidarConfig::hdl64()
        }
    }

    /// Velodyne VLP-16: 16 beams from +15 to -15 degrees, 0.2 degree step, 100 m.
    pub fn vlp16() -> LidarConfig {
        LidarConfig {
            name: "vlp16".into(),
            elevations_deg: linspace(15.0, -15.0, 16),
            azimuth_steps: 1800,
            max_range: 100.0,
            min_range: 1.0,
            range_noise: 0.03,
            ..LidarConfig::hdl64()
        }
    }

    /// Ouster OS1-64: 64 beams over a 33.2 degree vertical field (+16.6 to -16.6), 1024
    /// columns, 120 m.
    pub fn os1_64() -> LidarConfig {
        LidarConfig {
            name: "os1-64".into(),
            elevations_deg: linspace(16.6, -16.6, 64),
            azimuth_steps: 1024,
            max_range: 120.0,
            min_range: 0.8,
            range_noise: 0.03,
            ..LidarConfig::hdl64()
        }
    }

    /// A preset by name (`hdl64`, `hdl32`, `vlp16`, `os1-64`).
    pub fn preset(name: &str) -> Option<LidarConfig> {
        match name.to_ascii_lowercase().as_str() {
            "hdl64" | "hdl-64" | "hdl64e" => Some(Self::hdl64()),
            "hdl32" | "hdl-32" | "hdl32e" => Some(Self::hdl32()),
            "vlp16" | "vlp-16" => Some(Self::vlp16()),
            "os1-64" | "os164" | "os1_64" => Some(Self::os1_64()),
            _ => None,
        }
    }

    /// A preset name, or else the path of a JSON file of this struct's fields.
    ///
    /// # Errors
    /// [`semgraph::Error::Io`] when the file cannot be read, [`Error::Config`] when it is malformed
    /// or fails [`LidarConfig::validate`].
    pub fn from_name_or_file(spec: &str) -> Result<LidarConfig> {
        match Self::preset(spec) {
            Some(config) => Ok(config),
            None => Self::from_file(Path::new(spec)),
        }
    }

    /// Reads a sensor from a JSON file of this struct's fields.
    ///
    /// # Errors
    /// As [`LidarConfig::from_name_or_file`].
    pub fn from_file(path: &Path) -> Result<LidarConfig> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        let config: LidarConfig = serde_json::from_str(&text)
            .map_err(|e| Error::config(path.display().to_string(), e.to_string()))?;
        config
            .validate()
            .map_err(|reason| Error::config(path.display().to_string(), reason))?;
        Ok(config)
    }

    /// The sensor as pretty JSON, in the format [`LidarConfig::from_file`] reads.
    ///
    /// # Errors
    /// The serialiser's error (none is known for this plain struct).
    pub fn to_json(&self) -> serde_json::Result<String> {
        serde_json::to_string_pretty(self)
    }

    /// Checks that the values make sense.
    ///
    /// # Errors
    /// A message naming the first bad field.
    pub fn validate(&self) -> std::result::Result<(), String> {
        if self.elevations_deg.is_empty() || self.elevations_deg.len() > 512 {
            return Err(format!("{} beams", self.elevations_deg.len()));
        }
        if let Some(e) = self
            .elevations_deg
            .iter()
            .find(|e| !(e.is_finite() && e.abs() < 89.0))
        {
            return Err(format!("beam elevation {e} degrees"));
        }
        if !(1..=100_000).contains(&self.azimuth_steps) {
            return Err(format!("{} azimuth steps", self.azimuth_steps));
        }
        if !(self.max_range.is_finite() && self.max_range > self.min_range && self.min_range >= 0.0)
        {
            return Err(format!("range {}..{} m", self.min_range, self.max_range));
        }
        for (name, p) in [("dropout", self.dropout), ("far_dropout", self.far_dropout)] {
            if !(0.0..=1.0).contains(&p) {
                return Err(format!("{name} {p} is not a probability"));
            }
        }
        if !(self.range_noise.is_finite() && self.range_noise >= 0.0) {
            return Err(format!("range noise {}", self.range_noise));
        }
        if !(self.mount_height.is_finite() && self.mount_height > 0.0) {
            return Err(format!("mount height {}", self.mount_height));
        }
        let positive = [
            ("motion_distortion.rate_hz", self.motion_distortion.rate_hz),
            (
                "ray_drop.range_at_80_percent",
                self.ray_drop.range_at_80_percent,
            ),
            ("ray_drop.threshold_spread", self.ray_drop.threshold_spread),
            ("remission.reference_range", self.remission.reference_range),
        ];
        if let Some((name, v)) = positive.iter().find(|(_, v)| !(v.is_finite() && *v > 0.0)) {
            return Err(format!("{name} {v} must be positive"));
        }
        let non_negative = [
            (
                "ray_drop.incidence_exponent",
                self.ray_drop.incidence_exponent,
            ),
            (
                "ray_drop.noise_at_threshold",
                self.ray_drop.noise_at_threshold,
            ),
            (
                "remission.incidence_exponent",
                self.remission.incidence_exponent,
            ),
            ("remission.range_exponent", self.remission.range_exponent),
            ("remission.noise", self.remission.noise),
        ];
        if let Some((name, v)) = non_negative
            .iter()
            .find(|(_, v)| !(v.is_finite() && *v >= 0.0))
        {
            return Err(format!("{name} {v} must be at least 0"));
        }
        Ok(())
    }

    /// Number of rays of one revolution.
    pub fn rays_per_scan(&self) -> usize {
        self.elevations_deg.len() * self.azimuth_steps
    }

    /// Unit ray directions in the sensor frame, beam-major (beam 0 at every azimuth, then
    /// beam 1, ...), column `a` at azimuth `pi - 2 pi a / azimuth_steps`: starting backwards
    /// (-x), then left, forwards and right (clockwise seen from above), the Velodyne's
    /// column order in KITTI files.
    pub fn directions(&self) -> Vec<[f32; 3]> {
        self.direction_iter().collect()
    }

    /// The directions of [`LidarConfig::directions`], one sine and cosine per beam and per
    /// column.
    pub(crate) fn direction_iter(&self) -> impl Iterator<Item = [f32; 3]> + '_ {
        let columns: Vec<(f32, f32)> = (0..self.azimuth_steps)
            .map(|a| {
                let az = std::f32::consts::PI
                    - std::f32::consts::TAU * a as f32 / self.azimuth_steps as f32;
                az.sin_cos()
            })
            .collect();
        self.elevations_deg.iter().flat_map(move |e| {
            let (se, ce) = e.to_radians().sin_cos();
            columns
                .clone()
                .into_iter()
                .map(move |(sa, ca)| [ce * ca, ce * sa, se])
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_are_valid_and_differ() {
        for name in ["hdl64", "hdl32", "vlp16", "os1-64"] {
            let c = LidarConfig::preset(name).unwrap();
            c.validate().unwrap();
            assert_eq!(c.directions().len(), c.rays_per_scan());
        }
        assert_eq!(LidarConfig::vlp16().elevations_deg.len(), 16);
        assert!(LidarConfig::preset("hdl65").is_none());
    }

    #[test]
    fn hdl64_has_kitti_resolution() {
        let c = LidarConfig::hdl64();
        let step = 360.0 / c.azimuth_steps as f32;
        assert!((0.08..=0.35).contains(&step), "{step}");
        assert!((120_000..140_000).contains(&c.rays_per_scan()));
        let dirs = c.directions();
        assert!(dirs.iter().all(|d| {
            let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            (n - 1.0).abs() < 1e-5
        }));
    }

    #[test]
    fn config_file_round_trips_and_bad_files_are_named() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("sensor.json");
        let mut c = LidarConfig::vlp16();
        c.name = "custom".into();
        std::fs::write(&path, c.to_json().unwrap()).unwrap();
        assert_eq!(
            LidarConfig::from_name_or_file(path.to_str().unwrap()).unwrap(),
            c
        );
        c.dropout = 2.0;
        std::fs::write(&path, c.to_json().unwrap()).unwrap();
        let err = LidarConfig::from_file(&path).unwrap_err();
        assert!(err.to_string().contains("sensor.json"), "{err}");
        assert!(err.to_string().contains("dropout"), "{err}");
        c.dropout = 0.0;
        c.motion_distortion.rate_hz = 0.0;
        std::fs::write(&path, c.to_json().unwrap()).unwrap();
        let err = LidarConfig::from_file(&path).unwrap_err();
        assert!(err.to_string().contains("rate_hz"), "{err}");
        // A file written before the phenomena existed still reads, with them on.
        let old = r#"{"name": "old", "elevations_deg": [0.0, -10.0], "azimuth_steps": 100,
            "max_range": 100.0, "min_range": 1.0, "range_noise": 0.02, "dropout": 0.0,
            "far_dropout": 0.0, "mount_height": 1.73}"#;
        std::fs::write(&path, old).unwrap();
        let read = LidarConfig::from_file(&path).unwrap();
        assert!(read.motion_distortion.enabled && read.ray_drop.enabled);
    }
}
