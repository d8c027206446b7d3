//! `calib.txt`: `calib_from_str`, then the camera poses mapped into the LiDAR frame.
#![no_main]

use libfuzzer_sys::fuzz_target;
use semgraph::calib::{calib_from_str, lidar_poses};
use semgraph::math::Iso3;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data)
        && let Ok(tr) = calib_from_str(Path::new("calib.txt"), text)
    {
        let _ = lidar_poses(&[Iso3::identity()], &tr);
    }
});
