//! The sweep of a spinning LiDAR: each azimuth column is measured at its own time, so a
//! moving sensor sees the world from a slightly different pose in every column (motion
//! distortion). KITTI's odometry scans are not deskewed, and neither are these.

use serde::{Deserialize, Serialize};

/// Where in the sweep a scan's timestamp (its pose in `poses.txt`) falls.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SweepTimestamp {
    /// At the first column (backwards).
    Start,
    /// Halfway, when the sensor faces forward: KITTI's cameras are triggered by the
    /// Velodyne as it faces forward (Geiger et al. 2013, Vision meets Robotics: The KITTI
    /// Dataset), and the poses are the cameras'.
    Middle,
    /// After the last column.
    End,
}

impl SweepTimestamp {
    /// The name as written in JSON: `start`, `middle` or `end`.
    pub fn name(self) -> &'static str {
        match self {
            SweepTimestamp::Start => "start",
            SweepTimestamp::Middle => "middle",
            SweepTimestamp::End => "end",
        }
    }
}

/// Motion distortion of a sweep.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MotionDistortion {
    /// Whether each column is cast from the pose at its own time; off: the whole scan from
    /// the pose at its timestamp.
    pub enabled: bool,
    /// Revolutions per second: 10, the HDL-64E's rate in KITTI (datasheet: 5-15 Hz).
    pub rate_hz: f32,
    /// Where the scan's timestamp falls in the sweep.
    pub timestamp: SweepTimestamp,
}

impl Default for MotionDistortion {
    fn default() -> Self {
        MotionDistortion {
            enabled: true,
            rate_hz: 10.0,
            timestamp: SweepTimestamp::Middle,
        }
    }
}

impl MotionDistortion {
    /// The time (seconds) of column `column` of `columns` relative to the scan's timestamp;
    /// 0 when distortion is off.
    pub fn column_time(&self, column: usize, columns: usize) -> f32 {
        if !self.enabled || columns == 0 || self.rate_hz <= 0.0 {
            return 0.0;
        }
        let f = column as f32 / columns as f32;
        let at = match self.timestamp {
            SweepTimestamp::Start => 0.0,
            SweepTimestamp::Middle => 0.5,
            SweepTimestamp::End => 1.0,
        };
        (f - at) / self.rate_hz
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn timestamp_names_are_the_json_names() {
        for t in [
            SweepTimestamp::Start,
            SweepTimestamp::Middle,
            SweepTimestamp::End,
        ] {
            assert_eq!(serde_json::to_value(t).unwrap(), t.name());
        }
    }

    #[test]
    fn columns_span_one_revolution_around_the_timestamp() {
        let m = MotionDistortion::default();
        assert_eq!(m.column_time(0, 2000), -0.05);
        assert_eq!(m.column_time(1000, 2000), 0.0);
        assert!((m.column_time(1999, 2000) - 0.04995).abs() < 1e-6);
        let start = MotionDistortion {
            timestamp: SweepTimestamp::Start,
            ..m.clone()
        };
        assert_eq!(start.column_time(0, 2000), 0.0);
        let off = MotionDistortion {
            enabled: false,
            ..m
        };
        assert_eq!(off.column_time(1999, 2000), 0.0);
    }
}
