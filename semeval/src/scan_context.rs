//! Scan Context (Kim and Kim, IROS 2018) and Intensity Scan Context (Wang et al., ICRA 2020):
//! a scan as a polar grid of rings by sectors around the sensor, each bin holding the highest
//! point (Scan Context) or the highest remission (ISC) that falls into it; two grids are
//! compared by the mean cosine distance of their sector columns at the best column shift
//! (the yaw between the scans).

use crate::{Error, Result};
use serde::{Deserialize, Serialize};

/// What a bin holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Channel {
    /// The maximum height of the bin's points above the ground (Scan Context).
    Height,
    /// The maximum remission of the bin's points (Intensity Scan Context).
    Intensity,
}

/// The grid of a descriptor.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ScanContextConfig {
    /// Rings (range bins) out to `max_range`.
    pub rings: usize,
    /// Sectors (azimuth bins) over 360 degrees.
    pub sectors: usize,
    /// Points farther than this (metres, in the x-y plane) are left out.
    pub max_range: f32,
    /// Added to every height so that the ground is near 0 and heights are non-negative
    /// (the sensor's height above the ground, metres; [`Channel::Height`] only).
    pub sensor_height: f32,
    /// What a bin holds.
    pub channel: Channel,
}

impl ScanContextConfig {
    /// Scan Context as in the paper and its public code: 20 rings, 60 sectors, 80 m, heights
    /// offset by a 2 m sensor height.
    pub fn scan_context() -> ScanContextConfig {
        ScanContextConfig {
            rings: 20,
            sectors: 60,
            max_range: 80.0,
            sensor_height: 2.0,
            channel: Channel::Height,
        }
    }

    /// Intensity Scan Context on the same grid: the maximum remission per bin.
    pub fn intensity() -> ScanContextConfig {
        ScanContextConfig {
            channel: Channel::Intensity,
            ..Self::scan_context()
        }
    }

    /// Checks that the grid can hold points.
    ///
    /// # Errors
    /// [`Error::Config`] for zero rings or sectors, a range that is not positive or a sensor
    /// height that is not finite.
    pub fn validate(&self) -> Result<()> {
        if self.rings == 0 || self.sectors == 0 {
            return Err(Error::Config(format!(
                "{} rings x {} sectors",
                self.rings, self.sectors
            )));
        }
        if !(self.max_range > 0.0 && self.max_range.is_finite()) {
            return Err(Error::Config(format!("max range {}", self.max_range)));
        }
        if !self.sensor_height.is_finite() {
            return Err(Error::Config(format!(
                "sensor height {}",
                self.sensor_height
            )));
        }
        Ok(())
    }
}

/// A descriptor: `rings x sectors` bins, stored ring by ring.
#[derive(Clone, Debug, PartialEq)]
pub struct ScanContext {
    rings: usize,
    sectors: usize,
    /// Bin values, `bins[ring * sectors + sector]`; bins without points hold 0.
    bins: Vec<f64>,
    /// Squared norm of each sector column, summed over the rings in order (as the column
    /// dot products in [`ScanContext::align`], so identical columns give equal sums).
    column_norms: Vec<f64>,
}

/// The best alignment of two descriptors.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Alignment {
    /// Mean cosine distance of the compared columns at the best shift, in [0, 2] (in
    /// [0, 1] for non-negative bins); 1 when no column pair could be compared.
    pub distance: f64,
    /// The shift, in sectors: column `c` of the first descriptor faced column
    /// `(c + shift) % sectors` of the second.
    pub shift: usize,
}

impl ScanContext {
    /// Builds the descriptor of a scan in the LiDAR frame (`remission` is read only for
    /// [`Channel::Intensity`]), in one pass over the points. Points beyond the range or with
    /// a non-finite coordinate are left out. A point at azimuth `a` degrees (counter-clockwise
    /// from x, in [0, 360)) and range `r` falls into sector `ceil(a / 360 * sectors) - 1` and
    /// ring `ceil(r / max_range * rings) - 1`, both clamped to the grid, as the reference
    /// code bins them.
    ///
    /// # Errors
    /// [`Error::Config`] for a grid that cannot hold points, or an intensity descriptor
    /// given a remission count other than the point count.
    pub fn new(
        xyz: &[[f32; 3]],
        remission: &[f32],
        config: &ScanContextConfig,
    ) -> Result<ScanContext> {
        config.validate()?;
        if matches!(config.channel, Channel::Intensity) && remission.len() != xyz.len() {
            return Err(Error::Config(format!(
                "{} remissions for {} points",
                remission.len(),
                xyz.len()
            )));
        }
        let (rings, sectors) = (config.rings, config.sectors);
        let mut bins = vec![f64::NEG_INFINITY; rings * sectors];
        let ring_scale = rings as f64 / f64::from(config.max_range);
        let sector_scale = sectors as f64 / 360.0;
        let height = f64::from(config.sensor_height);
        let max_range = f64::from(config.max_range);
        for (k, p) in xyz.iter().enumerate() {
            let (x, y) = (f64::from(p[0]), f64::from(p[1]));
            let value = match config.channel {
                Channel::Height => f64::from(p[2]) + height,
                Channel::Intensity => f64::from(remission[k]),
            };
            let range = (x * x + y * y).sqrt();
            if !(range <= max_range && value.is_finite()) {
                continue; // beyond the range, or NaN somewhere
            }
            // The azimuth in single precision (its inputs are), a third of the cost of f64.
            let mut azimuth = f64::from(p[1].atan2(p[0]).to_degrees());
            if azimuth < 0.0 {
                azimuth += 360.0;
            }
            let ring = bin_index(range * ring_scale, rings);
            let sector = bin_index(azimuth * sector_scale, sectors);
            let bin = &mut bins[ring * sectors + sector];
            *bin = bin.max(value);
        }
        for bin in &mut bins {
            if *bin == f64::NEG_INFINITY {
                *bin = 0.0;
            }
        }
        let mut column_norms = vec![0.0; sectors];
        for ring in bins.chunks_exact(sectors) {
            for (norm, v) in column_norms.iter_mut().zip(ring) {
                *norm += v * v;
            }
        }
        Ok(ScanContext {
            rings,
            sectors,
            bins,
            column_norms,
        })
    }

    /// Rings of the grid.
    pub fn rings(&self) -> usize {
        self.rings
    }

    /// Sectors of the grid.
    pub fn sectors(&self) -> usize {
        self.sectors
    }

    /// The value of a bin (0 when it has no points or is outside the grid).
    pub fn bin(&self, ring: usize, sector: usize) -> f64 {
        if ring < self.rings && sector < self.sectors {
            self.bins[ring * self.sectors + sector]
        } else {
            0.0
        }
    }

    /// The best alignment with `other` over every column shift (the full search; no ring-key
    /// or sector-key shortcut). Among equal distances the smallest shift wins.
    ///
    /// # Errors
    /// [`Error::Config`] when the two grids differ in shape.
    pub fn align(&self, other: &ScanContext) -> Result<Alignment> {
        if (self.rings, self.sectors) != (other.rings, other.sectors) {
            return Err(Error::Config(format!(
                "comparing a {}x{} grid with a {}x{} grid",
                self.rings, self.sectors, other.rings, other.sectors
            )));
        }
        let cosines = self.column_cosines(other);
        let s = self.sectors;
        let mut best = Alignment {
            distance: f64::INFINITY,
            shift: 0,
        };
        for shift in 0..s {
            // Column c faces column (c + shift) % s: the shifted diagonal of the matrix.
            let mut similarity = 0.0;
            let mut compared = 0usize;
            let facing = (shift..s).chain(0..shift);
            for (c, d) in facing.enumerate() {
                let cos = cosines[c * s + d];
                if !cos.is_nan() {
                    similarity += cos;
                    compared += 1;
                }
            }
            // With no column pair to compare, nothing is alike.
            let distance = if compared == 0 {
                1.0
            } else {
                1.0 - similarity / compared as f64
            };
            if distance < best.distance {
                best = Alignment { distance, shift };
            }
        }
        Ok(best)
    }

    /// The cosine of every column `c` of this descriptor with every column `d` of `other`,
    /// at `[c * sectors + d]`; NaN where either column is all zero (such pairs are skipped,
    /// as in the reference code). The dot products of column `c` with all of `other`'s are
    /// accumulated ring by ring, in the order the column norms were.
    fn column_cosines(&self, other: &ScanContext) -> Vec<f64> {
        let s = self.sectors;
        let mut cosines = vec![f64::NAN; s * s];
        let mut dots = vec![0.0; s];
        for (c, row) in cosines.chunks_exact_mut(s).enumerate() {
            let na = self.column_norms[c];
            if na == 0.0 {
                continue;
            }
            dots.fill(0.0);
            for (mine, theirs) in self.bins.chunks_exact(s).zip(other.bins.chunks_exact(s)) {
                let a = mine[c];
                for (dot, b) in dots.iter_mut().zip(theirs) {
                    *dot += a * b;
                }
            }
            for ((cos, dot), &nb) in row.iter_mut().zip(&dots).zip(&other.column_norms) {
                if nb != 0.0 {
                    *cos = dot / (na * nb).sqrt();
                }
            }
        }
        cosines
    }

    /// A similarity where higher means more alike: `1 - distance` of the best alignment (in
    /// [0, 1] for non-negative bins), so the descriptors are scored like the networks.
    ///
    /// # Errors
    /// As [`ScanContext::align`].
    pub fn similarity(&self, other: &ScanContext) -> Result<f64> {
        Ok(1.0 - self.align(other)?.distance)
    }
}

/// `ceil(scaled) - 1` clamped to `0..len`, the reference code's binning.
fn bin_index(scaled: f64, len: usize) -> usize {
    (scaled.ceil() as usize).clamp(1, len) - 1
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// A scan of points at the centres of random bins of the 20 x 60 grid (so that rotating
    /// by whole sectors keeps every point well inside a bin), random heights and remissions.
    fn bin_centred_scan(seed: u64) -> (Vec<[f32; 3]>, Vec<f32>) {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut xyz = Vec::new();
        let mut remission = Vec::new();
        for _ in 0..3000 {
            let ring = rng.random_range(0..20) as f64;
            let sector = rng.random_range(0..60) as f64;
            let r = (ring + 0.5) * 4.0;
            let a = ((sector + 0.5) * 6.0).to_radians();
            xyz.push([
                (r * a.cos()) as f32,
                (r * a.sin()) as f32,
                rng.random_range(-1.9..8.0),
            ]);
            remission.push(rng.random_range(0.0..1.0));
        }
        (xyz, remission)
    }

    /// Rotates points about the z axis by `degrees`.
    fn rotate(xyz: &[[f32; 3]], degrees: f64) -> Vec<[f32; 3]> {
        let (s, c) = degrees.to_radians().sin_cos();
        xyz.iter()
            .map(|p| {
                let (x, y) = (f64::from(p[0]), f64::from(p[1]));
                [(c * x - s * y) as f32, (s * x + c * y) as f32, p[2]]
            })
            .collect()
    }

    #[test]
    fn bins_follow_the_reference_layout() {
        let config = ScanContextConfig::scan_context();
        // Range 5 m (ring 1 of 4 m rings), azimuth 90 degrees (sector 14: (84, 90]),
        // height -1.5 + 2; a lower point in the same bin; one beyond 80 m.
        let xyz = [[0.0, 5.0, -1.5], [0.0, 5.0, -1.7], [0.0, 81.0, 3.0]];
        let sc = ScanContext::new(&xyz, &[0.3, 0.9, 0.5], &config).unwrap();
        assert_eq!(sc.bin(1, 14), 0.5);
        let nonzero = (0..20)
            .flat_map(|r| (0..60).map(move |s| (r, s)))
            .filter(|&(r, s)| sc.bin(r, s) != 0.0)
            .count();
        assert_eq!(nonzero, 1);
        let isc =
            ScanContext::new(&xyz, &[0.3, 0.9, 0.5], &ScanContextConfig::intensity()).unwrap();
        assert_eq!(isc.bin(1, 14), f64::from(0.9f32));
        // Negative y: azimuth 270 degrees, sector 44 ((264, 270]); ring 19 at 79 m.
        let sc = ScanContext::new(&[[0.0, -79.0, 0.0]], &[0.0], &config).unwrap();
        assert_eq!(sc.bin(19, 44), 2.0);
    }

    #[test]
    fn a_scan_rotated_by_whole_sectors_is_at_distance_zero() {
        for channel in [
            ScanContextConfig::scan_context(),
            ScanContextConfig::intensity(),
        ] {
            let (xyz, remission) = bin_centred_scan(7);
            let a = ScanContext::new(&xyz, &remission, &channel).unwrap();
            for sectors in [0usize, 1, 13, 59] {
                let rotated = rotate(&xyz, sectors as f64 * 6.0);
                let b = ScanContext::new(&rotated, &remission, &channel).unwrap();
                let best = a.align(&b).unwrap();
                assert_eq!(best.distance, 0.0, "{channel:?} rotated {sectors}");
                assert_eq!(best.shift, sectors);
                assert_eq!(a.similarity(&b).unwrap(), 1.0);
            }
        }
    }

    /// A constructed street: 300 poles of random heights (0.5 to 12 m) and remissions
    /// scattered over 300 m x 60 m, seen from `(x, y)` as vertical lines of points (ground at
    /// 2 m below the sensor), in the sensor's frame turned by `yaw` degrees.
    fn street_scan(x: f64, y: f64, yaw: f64) -> (Vec<[f32; 3]>, Vec<f32>) {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let mut xyz = Vec::new();
        let mut remission = Vec::new();
        for _ in 0..300 {
            let (px, py) = (
                rng.random_range(-150.0..150.0),
                rng.random_range(-30.0..30.0),
            );
            let height: f64 = rng.random_range(0.5..12.0);
            let r: f32 = rng.random_range(0.05..1.0);
            for k in 0..20 {
                let z = -2.0 + height * f64::from(k) / 19.0;
                xyz.push([(px - x) as f32, (py - y) as f32, z as f32]);
                remission.push(r);
            }
        }
        (rotate(&xyz, yaw), remission)
    }

    #[test]
    fn a_nearby_scan_is_closer_than_a_far_one() {
        for config in [
            ScanContextConfig::scan_context(),
            ScanContextConfig::intensity(),
        ] {
            let describe = |x, y, yaw| {
                let (xyz, remission) = street_scan(x, y, yaw);
                ScanContext::new(&xyz, &remission, &config).unwrap()
            };
            let here = describe(0.0, 0.0, 0.0);
            // 1.5 m along the street and turned by 37 degrees; 3 m aside; 40 m on.
            let near = here.align(&describe(1.5, 0.0, 37.0)).unwrap();
            let aside = here.align(&describe(0.0, 3.0, 0.0)).unwrap();
            let far = here.align(&describe(40.0, 0.0, 0.0)).unwrap();
            assert!(
                near.distance < far.distance && aside.distance < far.distance,
                "{config:?}: near {near:?}, aside {aside:?}, far {far:?}"
            );
            // The 37 degree turn is found: about 6 sectors.
            assert!((5..=7).contains(&near.shift), "{near:?}");
        }
    }

    #[test]
    fn empty_and_mismatched_grids() {
        let config = ScanContextConfig::scan_context();
        let empty = ScanContext::new(&[], &[], &config).unwrap();
        assert_eq!(empty.align(&empty).unwrap().distance, 1.0);
        let small = ScanContextConfig {
            rings: 10,
            ..config
        };
        let other = ScanContext::new(&[], &[], &small).unwrap();
        assert!(matches!(empty.align(&other), Err(Error::Config(_))));
        let bad = ScanContextConfig {
            sectors: 0,
            ..config
        };
        assert!(ScanContext::new(&[], &[], &bad).is_err());
        let no_height = ScanContextConfig {
            sensor_height: f32::NAN,
            ..config
        };
        assert!(matches!(
            ScanContext::new(&[], &[], &no_height),
            Err(Error::Config(m)) if m.contains("sensor height")
        ));
        let intensity = ScanContextConfig::intensity();
        assert!(matches!(
            ScanContext::new(&[[1.0, 1.0, 0.0]], &[], &intensity),
            Err(Error::Config(m)) if m.contains("0 remissions for 1 points")
        ));
        // Non-finite points are left out.
        let sc = ScanContext::new(&[[f32::NAN, 1.0, 0.0]], &[0.5], &config).unwrap();
        assert_eq!(sc.align(&sc).unwrap().distance, 1.0);
    }
}
