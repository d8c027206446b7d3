//! The road network: the trajectory's path as a polyline with a grid index for
//! nearest-segment queries. Streets are laid out by distance to it.

use std::collections::HashMap;

/// Samples closer than this (metres) to the previous kept one are skipped.
const SAMPLE_SPACING: f32 = 2.0;
/// Consecutive samples further apart than this are not joined (a gap in the poses).
const MAX_SEGMENT: f32 = 15.0;
/// Cell side of the segment index (metres).
const CELL: f32 = 16.0;

/// The answer of [`Road::nearest`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct RoadHit {
    /// Distance from the query to the centreline (metres).
    pub dist: f32,
    /// Closest centreline point (x, y).
    pub closest: [f32; 2],
    /// Unit direction of the closest segment.
    pub tangent: [f32; 2],
    /// +1 when the query lies left of the segment's direction, -1 when right.
    pub side: f32,
    /// Ground height under the closest centreline point.
    pub ground: f32,
    /// Arc length of the closest point along the polyline.
    pub arc: f32,
}

/// The centreline polyline with a grid index.
#[derive(Clone, Debug)]
pub(crate) struct Road {
    /// Ground-level samples: x, y, ground height.
    pts: Vec<[f32; 3]>,
    /// Arc length at each sample.
    arc: Vec<f32>,
    /// Cell -> segments within `reach` of the cell.
    grid: HashMap<(i32, i32), Vec<u32>>,
    /// Queries further than this from every segment answer `None`.
    reach: f32,
}

fn cell_of(x: f32, y: f32) -> (i32, i32) {
    ((x / CELL).floor() as i32, (y / CELL).floor() as i32)
}

impl Road {
    /// A road along ground-level positions `(x, y, ground height)`, answering queries
    /// within `reach` metres.
    pub(crate) fn new(positions: &[[f32; 3]], reach: f32) -> Road {
        let mut pts: Vec<[f32; 3]> = Vec::new();
        for p in positions {
            let far = pts
                .last()
                .is_none_or(|q: &[f32; 3]| (p[0] - q[0]).hypot(p[1] - q[1]) >= SAMPLE_SPACING);
            if far {
                pts.push(*p);
            }
        }
        let mut arc = Vec::with_capacity(pts.len());
        let mut s = 0.0;
        for (i, p) in pts.iter().enumerate() {
            if i > 0 {
                s += (p[0] - pts[i - 1][0]).hypot(p[1] - pts[i - 1][1]);
            }
            arc.push(s);
        }
        let segs: Vec<u32> = (0..pts.len().saturating_sub(1))
            .filter(|&i| {
                let (a, b) = (pts[i], pts[i + 1]);
                (a[0] - b[0]).hypot(a[1] - b[1]) <= MAX_SEGMENT
            })
            .map(|i| i as u32)
            .collect();
        let mut grid: HashMap<(i32, i32), Vec<u32>> = HashMap::new();
        for &s in &segs {
            let (a, b) = (pts[s as usize], pts[s as usize + 1]);
            let (lo, hi) = (
                cell_of(a[0].min(b[0]) - reach, a[1].min(b[1]) - reach),
                cell_of(a[0].max(b[0]) + reach, a[1].max(b[1]) + reach),
            );
            for ix in lo.0..=hi.0 {
                for iy in lo.1..=hi.1 {
                    grid.entry((ix, iy)).or_default().push(s);
                }
            }
        }
        Road {
            pts,
            arc,
            grid,
            reach,
        }
    }

    /// The closest centreline point to `(x, y)` within the road's reach.
    pub(crate) fn nearest(&self, x: f32, y: f32) -> Option<RoadHit> {
        let candidates = self.grid.get(&cell_of(x, y))?;
        let mut best: Option<(f32, u32, f32)> = None; // (dist^2, seg, t)
        for &s in candidates {
            let (a, b) = (self.pts[s as usize], self.pts[s as usize + 1]);
            let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
            let len2 = (dx * dx + dy * dy).max(1e-12);
            let t = (((x - a[0]) * dx + (y - a[1]) * dy) / len2).clamp(0.0, 1.0);
            let (px, py) = (a[0] + t * dx - x, a[1] + t * dy - y);
            let d2 = px * px + py * py;
            if best.is_none_or(|(bd, _, _)| d2 < bd) {
                best = Some((d2, s, t));
            }
        }
        let (d2, s, t) = best?;
        let dist = d2.sqrt();
        if dist > self.reach {
            return None;
        }
        let (a, b) = (self.pts[s as usize], self.pts[s as usize + 1]);
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let len = dx.hypot(dy).max(1e-6);
        let tangent = [dx / len, dy / len];
        let closest = [a[0] + t * dx, a[1] + t * dy];
        let cross = tangent[0] * (y - closest[1]) - tangent[1] * (x - closest[0]);
        Some(RoadHit {
            dist,
            closest,
            tangent,
            side: if cross >= 0.0 { 1.0 } else { -1.0 },
            ground: a[2] + t * (b[2] - a[2]),
            arc: self.arc[s as usize] + t * len,
        })
    }

    /// Whether a segment running at more than about 35 degrees to `tangent` (unit) passes
    /// within `radius` metres of `(x, y)`: a crossing or joining street, or a sharp bend.
    /// Both directions of travel count alike, so revisits agree.
    pub(crate) fn crossing_within(&self, x: f32, y: f32, tangent: [f32; 2], radius: f32) -> bool {
        let Some(candidates) = self.grid.get(&cell_of(x, y)) else {
            return false;
        };
        candidates.iter().any(|&s| {
            let (a, b) = (self.pts[s as usize], self.pts[s as usize + 1]);
            let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
            let len2 = (dx * dx + dy * dy).max(1e-12);
            let cos = (dx * tangent[0] + dy * tangent[1]) / len2.sqrt();
            if cos.abs() > 0.82 {
                return false;
            }
            let t = (((x - a[0]) * dx + (y - a[1]) * dy) / len2).clamp(0.0, 1.0);
            (a[0] + t * dx - x).hypot(a[1] + t * dy - y) < radius
        })
    }

    /// Total arc length.
    pub(crate) fn length(&self) -> f32 {
        self.arc.last().copied().unwrap_or(0.0)
    }

    /// Position (x, y, ground) and unit tangent at arc length `s` (clamped).
    pub(crate) fn at_arc(&self, s: f32) -> Option<([f32; 3], [f32; 2])> {
        if self.pts.len() < 2 {
            return None;
        }
        let i = self
            .arc
            .partition_point(|&a| a <= s)
            .clamp(1, self.pts.len() - 1)
            - 1;
        let (a, b) = (self.pts[i], self.pts[i + 1]);
        let len = (self.arc[i + 1] - self.arc[i]).max(1e-6);
        let t = ((s - self.arc[i]) / len).clamp(0.0, 1.0);
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let l = dx.hypot(dy).max(1e-6);
        Some((
            [a[0] + t * dx, a[1] + t * dy, a[2] + t * (b[2] - a[2])],
            [dx / l, dy / l],
        ))
    }

    /// Ground-level samples (x, y, height).
    pub(crate) fn samples(&self) -> &[[f32; 3]] {
        &self.pts
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_on_a_straight_road() {
        let pts: Vec<[f32; 3]> = (0..100).map(|i| [i as f32, 0.0, 0.5]).collect();
        let road = Road::new(&pts, 30.0);
        assert_eq!(road.samples().len(), 50); // resampled every 2 m
        let hit = road.nearest(10.3, 4.0).unwrap();
        assert!((hit.dist - 4.0).abs() < 1e-4);
        assert_eq!(hit.side, 1.0);
        assert!((hit.arc - 10.3).abs() < 1e-3);
        assert_eq!(road.nearest(10.0, -3.0).unwrap().side, -1.0);
        assert!(road.nearest(10.0, 31.0).is_none());
        let (p, t) = road.at_arc(20.5).unwrap();
        assert!((p[0] - 20.5).abs() < 1e-4 && t == [1.0, 0.0]);
    }

    #[test]
    fn crossings_are_found_and_revisits_are_not_crossings() {
        // East along y = 0, back west along y = 0.5 (a revisit), then north along x = 50.
        let mut pts: Vec<[f32; 3]> = (0..50).map(|i| [i as f32 * 2.0, 0.0, 0.0]).collect();
        pts.extend((0..50).rev().map(|i| [i as f32 * 2.0, 0.5, 0.0]));
        pts.extend((0..50).map(|i| [50.0, -50.0 + i as f32 * 2.0, 0.0]));
        let road = Road::new(&pts, 30.0);
        assert!(road.crossing_within(40.0, 2.0, [1.0, 0.0], 12.0));
        assert!(!road.crossing_within(30.0, 2.0, [1.0, 0.0], 12.0));
        assert!(!road.crossing_within(30.0, 2.0, [-1.0, 0.0], 12.0));
    }

    #[test]
    fn gaps_are_not_joined() {
        let mut pts: Vec<[f32; 3]> = (0..10).map(|i| [i as f32 * 2.0, 0.0, 0.0]).collect();
        pts.extend((0..10).map(|i| [100.0 + i as f32 * 2.0, 0.0, 0.0]));
        let road = Road::new(&pts, 20.0);
        assert!(road.nearest(60.0, 0.0).is_none());
    }
}
