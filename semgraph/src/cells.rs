//! Binning points into cubic cells: the shared spatial index of clustering and edge search.

use crate::math::Aabb;
use rustc_hash::FxHashMap;

/// Integer coordinates of a cell.
pub(crate) type CellKey = [i32; 3];

/// One occupied cell: a run of the cell-sorted points and their box.
pub(crate) struct Cell {
    /// The cell's integer coordinates.
    pub key: CellKey,
    /// First point of the run in [`Cells::coords`].
    pub start: usize,
    /// One past the last point of the run.
    pub end: usize,
    /// Box of the cell's points.
    pub bounds: Aabb,
}

/// Points grouped by cell, with the occupied cells.
pub(crate) struct Cells {
    /// For each input point, the index of its cell in `cells`.
    pub cell_of_point: Vec<u32>,
    /// The coordinates of the points grouped by cell, one array per axis (so that distance
    /// loops run on whole SIMD registers).
    pub coords: [Vec<f32>; 3],
    /// Occupied cells, in the order of their first point.
    pub cells: Vec<Cell>,
    /// Key -> index into `cells`.
    index: CellIndex,
}

/// Points scored at once by [`Cells::nearest_sq`].
const LANES: usize = 8;
/// Marks an empty slot of a dense [`CellIndex`].
const EMPTY: u32 = u32::MAX;

/// Cell lookup by key within the box of the occupied keys, grown by a margin for neighbour
/// lookups: keys are numbered row-major in the box, so a neighbour at a fixed offset is at a
/// fixed distance in that numbering.
struct CellIndex {
    /// The smallest key of the box.
    origin: [i64; 3],
    /// The box's extent in cells.
    dims: [i64; 3],
    slots: Slots,
}

/// The cells of the box's keys.
enum Slots {
    /// An array over the box, when it has at most a few slots per point.
    Dense(Vec<u32>),
    /// A hash map of the occupied keys' numbers, otherwise.
    Sparse(FxHashMap<i128, u32>),
}

impl CellIndex {
    /// An empty index for `points` binned into cubes of `side`, with `margin` empty cells
    /// around the occupied box.
    fn for_points(points: &[[f32; 3]], side: f32, margin: i32) -> CellIndex {
        let [lo, hi] = bounds_of(points);
        let (low, high) = (cell_key(&lo, side), cell_key(&hi, side));
        let origin = low.map(|k| i64::from(k) - i64::from(margin));
        let dims =
            [0, 1, 2].map(|k| (i64::from(high[k]) + i64::from(margin) - origin[k] + 1).max(0));
        let slots = dims.iter().try_fold(1i64, |n, &d| n.checked_mul(d));
        let slots = match slots {
            Some(n) if !points.is_empty() && n <= 8 * points.len() as i64 + (1 << 16) => {
                Slots::Dense(vec![EMPTY; n as usize])
            }
            _ => Slots::Sparse(FxHashMap::default()),
        };
        CellIndex {
            origin,
            dims,
            slots,
        }
    }

    /// The number of `key` in the box, as an offset from key `origin`.
    fn number(&self, key: [i64; 3]) -> i128 {
        let [d0, d1, d2] = [0, 1, 2].map(|k| i128::from(key[k] - self.origin[k]));
        (d0 * i128::from(self.dims[1]) + d1) * i128::from(self.dims[2]) + d2
    }

    /// The number of an occupied `key` in the box.
    fn number_of(&self, key: CellKey) -> i128 {
        self.number(key.map(i64::from))
    }

    /// How far apart in the numbering two keys `d` apart are.
    fn stride(&self, d: CellKey) -> i128 {
        self.number(d.map(i64::from)) - self.number([0; 3])
    }
}

/// The smallest and the largest coordinates of `points` (infinite when there are none).
fn bounds_of(points: &[[f32; 3]]) -> [[f32; 3]; 2] {
    let mut lo = [f32::INFINITY; 3];
    let mut hi = [f32::NEG_INFINITY; 3];
    for p in points {
        grow(&mut lo, &mut hi, p);
    }
    [lo, hi]
}

/// Grows the box `lo..hi` to hold `p` (plain comparisons: points are finite).
#[inline(always)]
fn grow(lo: &mut [f32; 3], hi: &mut [f32; 3], p: &[f32; 3]) {
    for k in 0..3 {
        lo[k] = if p[k] < lo[k] { p[k] } else { lo[k] };
        hi[k] = if p[k] > hi[k] { p[k] } else { hi[k] };
    }
}

/// The cell of a point for cubes of `side`.
pub(crate) fn cell_key(p: &[f32; 3], side: f32) -> CellKey {
    p.map(|v| floor_to_i32(v / side))
}

/// `x.floor() as i32` (saturating) without the libm call (`floor` is not inlined on
/// baseline x86-64).
fn floor_to_i32(x: f32) -> i32 {
    let truncated = x as i32;
    if (truncated as f32) > x {
        truncated.saturating_sub(1)
    } else {
        truncated
    }
}

impl Cells {
    /// Bins `points` into cubes of `side` metres (a counting sort: one index lookup per point),
    /// ready for [`Cells::for_each_neighbour`] with offsets up to `reach` cells.
    pub fn new(points: &[[f32; 3]], side: f32, reach: i32) -> Cells {
        let mut index = CellIndex::for_points(points, side, reach);
        let mut keys: Vec<CellKey> = Vec::new();
        let mut counts: Vec<u32> = Vec::new();
        let mut new_cell = |key: CellKey| {
            keys.push(key);
            counts.push(0);
            (keys.len() - 1) as u32
        };
        let cell_of_point: Vec<u32> = match &mut index.slots {
            Slots::Dense(slots) => {
                // A box of at most a few slots per point: plain `i64` numbers.
                let (origin, dims) = (index.origin, index.dims);
                points
                    .iter()
                    .map(|p| {
                        let key = cell_key(p, side);
                        let d = |k: usize| i64::from(key[k]) - origin[k];
                        let slot = &mut slots[((d(0) * dims[1] + d(1)) * dims[2] + d(2)) as usize];
                        if *slot == EMPTY {
                            *slot = new_cell(key);
                        }
                        *slot
                    })
                    .collect()
            }
            Slots::Sparse(_) => {
                let mut map = FxHashMap::default();
                let cells = points
                    .iter()
                    .map(|p| {
                        let key = cell_key(p, side);
                        *map.entry(index.number_of(key))
                            .or_insert_with(|| new_cell(key))
                    })
                    .collect();
                index.slots = Slots::Sparse(map);
                cells
            }
        };
        for &cell in &cell_of_point {
            counts[cell as usize] += 1;
        }
        // Counting sort: each cell's run starts after the runs of the cells before it.
        let mut next: Vec<usize> = Vec::with_capacity(counts.len());
        let mut total = 0;
        for &c in &counts {
            next.push(total);
            total += c as usize;
        }
        let starts = next.clone();
        let mut coords = [(); 3].map(|_| vec![0f32; points.len()]);
        let mut bounds = vec![[[f32::INFINITY; 3], [f32::NEG_INFINITY; 3]]; counts.len()];
        for (p, &cell) in points.iter().zip(&cell_of_point) {
            let cell = cell as usize;
            let at = next[cell];
            next[cell] += 1;
            for (axis, &v) in coords.iter_mut().zip(p) {
                axis[at] = v;
            }
            let [lo, hi] = &mut bounds[cell];
            grow(lo, hi, p);
        }
        let cells = (keys.into_iter().zip(starts).zip(counts).zip(bounds))
            .map(|(((key, start), count), [lo, hi])| Cell {
                key,
                start,
                end: start + count as usize,
                bounds: Aabb::new(glam_vec(&lo), glam_vec(&hi)),
            })
            .collect();
        Cells {
            cell_of_point,
            coords,
            cells,
            index,
        }
    }

    /// Calls `visit(a, b)` for every occupied cell `a` and every occupied cell `b` at
    /// `a.key + d` for `d` in `offsets` (each within the `reach` given to [`Cells::new`]).
    pub fn for_each_neighbour(&self, offsets: &[CellKey], mut visit: impl FnMut(usize, usize)) {
        let strides: Vec<i128> = offsets.iter().map(|&d| self.index.stride(d)).collect();
        match &self.index.slots {
            Slots::Dense(slots) => {
                // The margin keeps every neighbour inside the array.
                let strides: Vec<isize> = strides.iter().map(|&s| s as isize).collect();
                for (a, cell) in self.cells.iter().enumerate() {
                    let slot = self.index.number_of(cell.key) as usize;
                    for &stride in &strides {
                        let b = slots[slot.wrapping_add_signed(stride)];
                        if b != EMPTY {
                            visit(a, b as usize);
                        }
                    }
                }
            }
            Slots::Sparse(map) => {
                for (a, cell) in self.cells.iter().enumerate() {
                    let number = self.index.number_of(cell.key);
                    for &stride in &strides {
                        if let Some(&b) = map.get(&(number + stride)) {
                            visit(a, b as usize);
                        }
                    }
                }
            }
        }
    }

    /// How cells are looked up (`"dense"` or `"sparse"`), for tests.
    #[cfg(test)]
    pub fn index_kind(&self) -> &'static str {
        match self.index.slots {
            Slots::Dense(_) => "dense",
            Slots::Sparse(_) => "sparse",
        }
    }

    /// The `k`-th grouped point.
    pub fn point(&self, k: usize) -> [f32; 3] {
        [self.coords[0][k], self.coords[1][k], self.coords[2][k]]
    }

    /// The smallest squared distance from `p` to the points of `cell`; it stops early, with
    /// some value at most `stop_at`, once a point is within `stop_at`.
    pub fn nearest_sq(&self, p: [f32; 3], cell: &Cell, stop_at: f32) -> f32 {
        let range = cell.start..cell.end;
        let [xs, ys, zs] = self.coords.each_ref().map(|c| &c[range.clone()]);
        let (xc, yc, zc) = (
            xs.chunks_exact(LANES),
            ys.chunks_exact(LANES),
            zs.chunks_exact(LANES),
        );
        let tail = (xc.remainder(), yc.remainder(), zc.remainder());
        // One running minimum per lane; the loop compiles to packed float operations.
        let mut lanes = [f32::INFINITY; LANES];
        for ((x, y), z) in xc.zip(yc).zip(zc) {
            for l in 0..LANES {
                let d = distance_sq(&p, &[x[l], y[l], z[l]]);
                lanes[l] = if d < lanes[l] { d } else { lanes[l] };
            }
            if lanes.iter().fold(false, |hit, &d| hit | (d <= stop_at)) {
                break;
            }
        }
        let best = lanes.into_iter().fold(f32::INFINITY, f32::min);
        (tail.0.iter().zip(tail.1).zip(tail.2))
            .map(|((&x, &y), &z)| distance_sq(&p, &[x, y, z]))
            .fold(best, f32::min)
    }
}

/// A point as parry's vector type.
pub(crate) fn glam_vec(p: &[f32; 3]) -> parry3d::math::Vector {
    parry3d::math::Vector::new(p[0], p[1], p[2])
}

/// Squared distance between two boxes (0 when they overlap).
pub(crate) fn aabb_distance_sq(a: &Aabb, b: &Aabb) -> f32 {
    let gap = (a.mins - b.maxs)
        .max(b.mins - a.maxs)
        .max(parry3d::math::Vector::ZERO);
    gap.length_squared()
}

/// Squared distance from a point to a box (0 inside).
pub(crate) fn point_aabb_distance_sq(p: &[f32; 3], b: &Aabb) -> f32 {
    let p = glam_vec(p);
    let gap = (b.mins - p)
        .max(p - b.maxs)
        .max(parry3d::math::Vector::ZERO);
    gap.length_squared()
}

/// Squared distance between two points.
pub(crate) fn distance_sq(p: &[f32; 3], q: &[f32; 3]) -> f32 {
    (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)
}
