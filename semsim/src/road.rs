//! The road network: the trajectory's path as a polyline with a grid index for
//! nearest-segment queries. Streets are laid out by distance to it.

use crate::noise::floor_i;
use rustc_hash::FxHashMap as HashMap;

/// Samples closer than this (metres) to the previous kept one are skipped.
const SAMPLE_SPACING: f32 = 2.0;
/// Consecutive samples further apart than this are not joined (a gap in the poses).
const MAX_SEGMENT: f32 = 15.0;
/// Cell side of the coarse segment index (metres).
const CELL: f32 = 16.0;
/// Cell side of the nearest-segment index (metres).
const FINE_CELL: f32 = 1.0;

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
    /// Index of the closest segment (its first sample).
    pub segment: u32,
    /// Parameter of the closest point on that segment, 0 at its first sample, 1 at its last.
    pub along: f32,
}

/// The centreline polyline with a grid index.
#[derive(Clone, Debug)]
pub(crate) struct Road {
    /// Ground-level samples: x, y, ground height.
    pts: Vec<[f32; 3]>,
    /// Arc length at each sample.
    arc: Vec<f32>,
    /// Segment `s` joins samples `s` and `s + 1`.
    segments: Vec<Segment>,
    /// Cell -> segments within `reach` of the cell.
    grid: CellLists,
    /// Fine cell -> the segments that are nearest to some point of the cell.
    fine: CellLists,
    /// Queries further than this from every segment answer `None`.
    reach: f32,
}

/// The direction `t` (unit) or its opposite, whichever points into the half plane
/// `x > 0` (or along `+y`): a street's direction without its sense, so that both directions
/// of travel agree. Components within 1e-6 of 0 count as 0, so that rounding does not flip
/// streets along the axes.
pub(crate) fn unsigned_direction(t: [f32; 2]) -> [f32; 2] {
    let flip = t[0] < -1e-6 || (t[0].abs() <= 1e-6 && t[1] < 0.0);
    if flip { [-t[0], -t[1]] } else { t }
}

/// Lists of segments per grid cell, stored densely over the bounding box of the cells.
#[derive(Clone, Debug, Default)]
struct CellLists {
    /// The lowest cell.
    origin: (i32, i32),
    /// Cells along x and y.
    size: (usize, usize),
    /// `items[offsets[c]..offsets[c + 1]]` are the segments of cell `c`.
    offsets: Vec<u32>,
    items: Vec<u32>,
}

impl CellLists {
    fn new(cells: &HashMap<(i32, i32), Vec<u32>>) -> CellLists {
        let Some(lo_x) = cells.keys().map(|c| c.0).min() else {
            return CellLists::default();
        };
        let lo_y = cells.keys().map(|c| c.1).min().unwrap_or(0);
        let hi_x = cells.keys().map(|c| c.0).max().unwrap_or(0);
        let hi_y = cells.keys().map(|c| c.1).max().unwrap_or(0);
        let size = ((hi_x - lo_x + 1) as usize, (hi_y - lo_y + 1) as usize);
        let mut offsets = Vec::with_capacity(size.0 * size.1 + 1);
        let mut items = Vec::new();
        offsets.push(0);
        for j in 0..size.1 {
            for i in 0..size.0 {
                let key = (lo_x + i as i32, lo_y + j as i32);
                items.extend(cells.get(&key).into_iter().flatten());
                offsets.push(items.len() as u32);
            }
        }
        CellLists {
            origin: (lo_x, lo_y),
            size,
            offsets,
            items,
        }
    }

    /// The segments of `cell` (empty outside the grid).
    fn get(&self, cell: (i32, i32)) -> &[u32] {
        let (i, j) = (cell.0 - self.origin.0, cell.1 - self.origin.1);
        if i < 0 || j < 0 || i as usize >= self.size.0 || j as usize >= self.size.1 {
            return &[];
        }
        let c = j as usize * self.size.0 + i as usize;
        &self.items[self.offsets[c] as usize..self.offsets[c + 1] as usize]
    }
}

fn cell_of(x: f32, y: f32) -> (i32, i32) {
    (floor_i(x / CELL) as i32, floor_i(y / CELL) as i32)
}

fn fine_cell_of(x: f32, y: f32) -> (i32, i32) {
    (floor_i(x / FINE_CELL) as i32, floor_i(y / FINE_CELL) as i32)
}

/// A segment of the centre line, ready for distance queries.
#[derive(Clone, Copy, Debug)]
struct Segment {
    /// Its first sample.
    a: [f32; 2],
    /// From its first sample to its last.
    d: [f32; 2],
    /// `1 / |d|^2`.
    inv_len2: f32,
    /// `|d|`.
    len: f32,
}

impl Segment {
    fn new(a: [f32; 3], b: [f32; 3]) -> Segment {
        let d = [b[0] - a[0], b[1] - a[1]];
        let len2 = (d[0] * d[0] + d[1] * d[1]).max(1e-12);
        Segment {
            a: [a[0], a[1]],
            d,
            inv_len2: 1.0 / len2,
            len: len2.sqrt(),
        }
    }

    /// Squared distance from `(x, y)` and the parameter of the closest point.
    fn distance2(&self, x: f32, y: f32) -> (f32, f32) {
        let (px, py) = (x - self.a[0], y - self.a[1]);
        let t = ((px * self.d[0] + py * self.d[1]) * self.inv_len2).clamp(0.0, 1.0);
        let (ex, ey) = (self.a[0] + t * self.d[0] - x, self.a[1] + t * self.d[1] - y);
        (ex * ex + ey * ey, t)
    }
}

/// For each fine cell within `reach` of the coarse grid's segments, the segments that may be
/// nearest to a point of the cell: on each pass of the path near the cell, the segment
/// nearest to the cell's centre and two neighbours either way (the foot point of a point
/// less than a cell away moves by about as much, less than a segment, unless the path
/// bends sharply around the point), for the passes that can be
/// nearest at all. With `c` the centre, `r` the cell's half diagonal and `d` the distance
/// from `c` to its nearest segment, a point of the cell is within `d + r` of that segment
/// and at least `|c - s| - r` from any segment `s`: passes further than `d + 2 r` from the
/// centre are left out.
fn fine_index(
    pts: &[[f32; 3]],
    grid: &HashMap<(i32, i32), Vec<u32>>,
    reach: f32,
) -> HashMap<(i32, i32), Vec<u32>> {
    let per = (CELL / FINE_CELL) as i32;
    let r = FINE_CELL * std::f32::consts::FRAC_1_SQRT_2;
    let mut fine = HashMap::default();
    let mut dist: Vec<(u32, f32)> = Vec::new();
    for (&(cx, cy), candidates) in grid {
        for fx in cx * per..(cx + 1) * per {
            for fy in cy * per..(cy + 1) * per {
                let (mx, my) = ((fx as f32 + 0.5) * FINE_CELL, (fy as f32 + 0.5) * FINE_CELL);
                dist.clear();
                dist.extend(candidates.iter().map(|&s| {
                    let seg = Segment::new(pts[s as usize], pts[s as usize + 1]);
                    (s, seg.distance2(mx, my).0.sqrt())
                }));
                dist.sort_unstable_by_key(|d| d.0);
                let nearest = dist.iter().map(|d| d.1).fold(f32::INFINITY, f32::min);
                if nearest.is_nan() || nearest - r > reach {
                    continue;
                }
                let mut kept: Vec<u32> = Vec::new();
                for (k, &(s, d)) in dist.iter().enumerate() {
                    // A local minimum along its pass (neighbours are consecutive segments).
                    let joined = |j: usize| dist[j].0.abs_diff(s) == 1;
                    let lower_before = k > 0 && joined(k - 1) && dist[k - 1].1 < d;
                    let lower_after = k + 1 < dist.len() && joined(k + 1) && dist[k + 1].1 <= d;
                    if lower_before || lower_after || d > nearest + 2.0 * r {
                        continue;
                    }
                    let around = &dist[k.saturating_sub(2)..(k + 3).min(dist.len())];
                    for &(j, _) in around {
                        if j.abs_diff(s) <= 2 && !kept.contains(&j) {
                            kept.push(j);
                        }
                    }
                }
                fine.insert((fx, fy), kept);
            }
        }
    }
    fine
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
        let mut grid: HashMap<(i32, i32), Vec<u32>> = HashMap::default();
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
        let fine = CellLists::new(&fine_index(&pts, &grid, reach));
        let segments = pts.windows(2).map(|w| Segment::new(w[0], w[1])).collect();
        Road {
            pts,
            arc,
            segments,
            grid: CellLists::new(&grid),
            fine,
            reach,
        }
    }

    /// The closest centreline point to `(x, y)` within the road's reach.
    pub(crate) fn nearest(&self, x: f32, y: f32) -> Option<RoadHit> {
        let candidates = self.fine.get(fine_cell_of(x, y));
        let mut best: Option<(f32, u32, f32)> = None; // (dist^2, seg, t)
        for &s in candidates {
            let (d2, t) = self.segments[s as usize].distance2(x, y);
            if best.is_none_or(|(bd, _, _)| d2 < bd) {
                best = Some((d2, s, t));
            }
        }
        let (d2, s, t) = best?;
        let dist = d2.sqrt();
        if dist > self.reach {
            return None;
        }
        let seg = &self.segments[s as usize];
        let (a, b) = (self.pts[s as usize], self.pts[s as usize + 1]);
        let len = seg.len.max(1e-6);
        let [dx, dy] = seg.d;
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
            segment: s,
            along: t,
        })
    }

    /// Whether a segment running at more than about 35 degrees to `tangent` (unit) passes
    /// within `radius` metres of `(x, y)`: a crossing or joining street, or a sharp bend.
    /// Both directions of travel count alike, so revisits agree.
    pub(crate) fn crossing_within(&self, x: f32, y: f32, tangent: [f32; 2], radius: f32) -> bool {
        self.grid.get(cell_of(x, y)).iter().any(|&s| {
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

    /// The position and unit direction (of the chord through its neighbours) of sample `i`.
    pub(crate) fn sample_frame(&self, i: usize) -> ([f32; 2], [f32; 2]) {
        let n = self.pts.len();
        let (a, b) = (self.pts[i.saturating_sub(1)], self.pts[(i + 1).min(n - 1)]);
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let l = dx.hypot(dy).max(1e-6);
        ([self.pts[i][0], self.pts[i][1]], [dx / l, dy / l])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Squared distance from `(x, y)` to the segment `a`-`b`, and the segment parameter of the
    /// closest point.
    fn segment_distance2(a: [f32; 3], b: [f32; 3], x: f32, y: f32) -> (f32, f32) {
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let len2 = (dx * dx + dy * dy).max(1e-12);
        let t = (((x - a[0]) * dx + (y - a[1]) * dy) / len2).clamp(0.0, 1.0);
        let (px, py) = (a[0] + t * dx - x, a[1] + t * dy - y);
        (px * px + py * py, t)
    }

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
    fn unsigned_directions_agree_for_both_senses() {
        for t in [
            [1.0, 0.0],
            [0.6, 0.8],
            [1e-9, 1.0],
            [-1e-9, 1.0],
            [0.0, -1.0],
        ] {
            let back = unsigned_direction([-t[0], -t[1]]);
            assert_eq!(unsigned_direction(t), back, "{t:?}");
        }
        assert_eq!(unsigned_direction([-0.6, 0.8]), [0.6, -0.8]);
    }

    #[test]
    fn gaps_are_not_joined() {
        let mut pts: Vec<[f32; 3]> = (0..10).map(|i| [i as f32 * 2.0, 0.0, 0.0]).collect();
        pts.extend((0..10).map(|i| [100.0 + i as f32 * 2.0, 0.0, 0.0]));
        let road = Road::new(&pts, 20.0);
        assert!(road.nearest(60.0, 0.0).is_none());
    }

    #[test]
    fn the_fine_index_finds_the_nearest_segment_of_a_brute_force_search() {
        // A winding road that comes back on itself.
        let pts: Vec<[f32; 3]> = (0..400)
            .map(|i| {
                let a = i as f32 * 0.02;
                [
                    60.0 * a.cos() + 5.0 * (3.0 * a).sin(),
                    40.0 * (2.0 * a).sin(),
                    0.0,
                ]
            })
            .collect();
        let road = Road::new(&pts, 30.0);
        let s = road.samples();
        let (mut checked, mut exact) = (0, 0);
        for k in 0..4000 {
            let (x, y) = ((k % 80) as f32 * 1.7 - 70.0, (k / 80) as f32 * 1.9 - 50.0);
            let brute = (0..s.len() - 1)
                .map(|i| segment_distance2(s[i], s[i + 1], x, y).0.sqrt())
                .fold(f32::INFINITY, f32::min);
            match road.nearest(x, y) {
                Some(hit) => {
                    // Exact but where the path bends sharply around the point.
                    assert!(
                        (hit.dist - brute).abs() < 0.02,
                        "{x} {y}: {} vs {brute}",
                        hit.dist
                    );
                    checked += 1;
                    exact += usize::from((hit.dist - brute).abs() < 1e-3);
                }
                None => assert!(brute > 30.0 - 1e-3, "{x} {y}: {brute}"),
            }
        }
        assert!(checked > 2000, "{checked}");
        assert!(exact as f64 > 0.99 * checked as f64, "{exact} of {checked}");
    }
}
