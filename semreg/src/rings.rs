//! Preprocessing: the ring (laser) of each point from its vertical angle, range limits and
//! the semantic filter. A KITTI `.bin` has no ring field; F-LOAM recovers it from the beam
//! elevations of the HDL-64E, and so do we.

use crate::semantics::ClassPolicy;
use crate::{Error, Result};
use semgraph::LabelledScan;

/// The beam elevations of a spinning LiDAR, top beam first.
#[derive(Clone, Debug, PartialEq)]
pub struct BeamLayout {
    elevations_deg: Vec<f32>,
    /// Per beam, the tangents of the lowest and highest elevation it takes: half the gap
    /// to its nearer neighbour either side (the whole layout's only gap for a lone beam).
    cells: Vec<(f32, f32)>,
}

impl BeamLayout {
    /// A layout from beam elevations in degrees, in any order.
    ///
    /// # Errors
    /// [`Error::Invalid`] when there are no beams or an elevation is not finite.
    pub fn new(mut elevations_deg: Vec<f32>) -> Result<BeamLayout> {
        if elevations_deg.is_empty() || elevations_deg.iter().any(|e| !e.is_finite()) {
            return Err(Error::invalid(
                "beam layout",
                "no beams or a non-finite elevation",
            ));
        }
        elevations_deg.sort_by(|a, b| b.total_cmp(a));
        Ok(BeamLayout::from_descending(elevations_deg))
    }

    fn from_descending(elevations_deg: Vec<f32>) -> BeamLayout {
        let e = &elevations_deg;
        let cells = (0..e.len())
            .map(|ring| {
                let spacing = match (ring.checked_sub(1), e.get(ring + 1)) {
                    (Some(up), Some(down)) => (e[up] - e[ring]).min(e[ring] - down),
                    (Some(up), None) => e[up] - e[ring],
                    (None, Some(down)) => e[ring] - down,
                    (None, None) => 180.0,
                };
                let tan = |deg: f32| deg.clamp(-89.9, 89.9).to_radians().tan();
                (tan(e[ring] - 0.5 * spacing), tan(e[ring] + 0.5 * spacing))
            })
            .collect();
        BeamLayout {
            elevations_deg,
            cells,
        }
    }

    /// The HDL-64E as F-LOAM models it: 32 beams from +2° down every 1/3°, then 32 from
    /// -8.83° down every 0.5°.
    pub fn hdl64() -> BeamLayout {
        let upper = (0..32).map(|i| 2.0 - i as f32 / 3.0);
        let lower = (0..32).map(|i| -8.83 - i as f32 * 0.5);
        BeamLayout::from_descending(upper.chain(lower).collect())
    }

    /// Number of beams.
    pub fn len(&self) -> usize {
        self.elevations_deg.len()
    }

    /// Whether the layout has no beams (never true for a constructed layout).
    pub fn is_empty(&self) -> bool {
        self.elevations_deg.is_empty()
    }

    /// The ring of a point: the beam nearest its elevation, or `None` when it is more than
    /// half a beam gap from every beam.
    pub fn ring(&self, p: &[f32; 3]) -> Option<usize> {
        // The tangent of the elevation, compared without a division or an arc tangent.
        let horizontal = (p[0] * p[0] + p[1] * p[1]).sqrt();
        if horizontal <= 0.0 {
            return None;
        }
        let (z, c) = (p[2], &self.cells);
        // The first beam whose cell starts at or below the point (cells descend).
        let ring = c.partition_point(|&(low, _)| low * horizontal > z);
        (ring < c.len() && z <= c[ring].1 * horizontal).then_some(ring)
    }
}

/// The kept points of a scan split by ring, in their order in the scan, with their labels.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Rings {
    /// Per ring, the points in scan order.
    pub points: Vec<Vec<[f32; 3]>>,
    /// Per ring, the matching label of each point.
    pub labels: Vec<Vec<u8>>,
}

/// Range limits of preprocessing, in metres from the sensor.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RangeLimits {
    /// Points closer than this are dropped (the vehicle itself).
    pub min: f32,
    /// Points farther than this are dropped.
    pub max: f32,
}

impl Default for RangeLimits {
    /// F-LOAM's KITTI settings: 3 m to 90 m.
    fn default() -> Self {
        RangeLimits {
            min: 3.0,
            max: 90.0,
        }
    }
}

/// Splits a scan into rings, dropping points outside `range`, outside the beam layout or of a
/// class `policy` drops.
pub fn split_rings(
    scan: &LabelledScan,
    beams: &BeamLayout,
    range: RangeLimits,
    policy: &ClassPolicy,
) -> Rings {
    let mut rings = Rings {
        points: vec![Vec::new(); beams.len()],
        labels: vec![Vec::new(); beams.len()],
    };
    let (min2, max2) = (range.min * range.min, range.max * range.max);
    for (p, label) in scan.scan.xyz.iter().zip(&scan.labels) {
        let r2 = p[0] * p[0] + p[1] * p[1] + p[2] * p[2];
        if !(min2..=max2).contains(&r2) {
            continue;
        }
        let (Some(label), Some(ring)) = (policy.label(label.semantic()), beams.ring(p)) else {
            continue;
        };
        rings.points[ring].push(*p);
        rings.labels[ring].push(label);
    }
    rings
}

#[cfg(test)]
mod tests {
    use super::*;
    use semgraph::{Label, Scan};

    fn at_elevation(deg: f32, range: f32) -> [f32; 3] {
        let e = deg.to_radians();
        [range * e.cos(), 0.0, range * e.sin()]
    }

    #[test]
    fn rings_follow_the_hdl64_beams() {
        let beams = BeamLayout::hdl64();
        assert_eq!(beams.len(), 64);
        assert_eq!(beams.ring(&at_elevation(2.0, 20.0)), Some(0));
        assert_eq!(beams.ring(&at_elevation(1.7, 20.0)), Some(1));
        assert_eq!(beams.ring(&at_elevation(-8.83, 20.0)), Some(32));
        assert_eq!(beams.ring(&at_elevation(-24.33, 20.0)), Some(63));
        assert_eq!(beams.ring(&at_elevation(5.0, 20.0)), None);
        assert_eq!(beams.ring(&at_elevation(-30.0, 20.0)), None);
    }

    #[test]
    fn split_drops_near_far_and_removed_points() {
        let xyz = vec![
            at_elevation(0.0, 10.0),
            at_elevation(0.0, 1.0),
            at_elevation(0.0, 200.0),
            at_elevation(-10.83, 10.0),
            at_elevation(0.0, 12.0),
        ];
        let labels = vec![
            Label::new(50, 0),
            Label::new(50, 0),
            Label::new(50, 0),
            Label::new(40, 0),
            Label::new(10, 3), // a car
        ];
        let scan = LabelledScan {
            scan: Scan {
                remission: vec![0.0; xyz.len()],
                xyz,
            },
            labels,
            dropped_non_finite: 0,
        };
        let map = semgraph::ClassMap::semantic_kitti();
        let policy = ClassPolicy::semantic(&map, &Default::default()).unwrap();
        let rings = split_rings(&scan, &BeamLayout::hdl64(), RangeLimits::default(), &policy);
        let counts: Vec<usize> = rings.points.iter().map(Vec::len).collect();
        assert_eq!(counts.iter().sum::<usize>(), 2);
        assert_eq!((counts[6], counts[36]), (1, 1));
        assert_eq!(rings.labels[6], vec![map.learning_class(50)]);
        let all = split_rings(
            &scan,
            &BeamLayout::hdl64(),
            RangeLimits::default(),
            &ClassPolicy::geometric(),
        );
        assert_eq!(all.points.iter().map(Vec::len).sum::<usize>(), 3);
    }
}
