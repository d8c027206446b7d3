//! Binning points into cubic cells: the shared spatial index of clustering and edge search.

use crate::math::Aabb;
use rustc_hash::FxHashMap;

/// Integer coordinates of a cell.
pub(crate) type CellKey = [i32; 3];

/// Bits per packed cell coordinate; coordinates beyond +/- 2^20 cells are clamped.
const KEY_BITS: u32 = 21;
const KEY_OFFSET: i64 = 1 << (KEY_BITS - 1);

/// One occupied cell: a run of the cell-sorted points and their box.
pub(crate) struct Cell {
    /// The cell's integer coordinates.
    pub key: CellKey,
    /// First point of the run in [`Cells::sorted`].
    pub start: usize,
    /// One past the last point of the run.
    pub end: usize,
    /// Box of the cell's points.
    pub bounds: Aabb,
}

/// Points grouped by cell, with the occupied cells.
pub(crate) struct Cells {
    /// For each grouped position, the index of the point in the input.
    pub order: Vec<u32>,
    /// The points, grouped by cell.
    pub sorted: Vec<[f32; 3]>,
    /// Occupied cells, in the order of their first point.
    pub cells: Vec<Cell>,
    /// Packed key -> index into `cells`.
    pub index: FxHashMap<u64, usize>,
}

/// The cell of a point for cubes of `side`.
pub(crate) fn cell_key(p: &[f32; 3], side: f32) -> CellKey {
    p.map(|v| floor_to_i32(v / side))
}

/// `x.floor() as i32` without the libm call (`floor` is not inlined on baseline x86-64).
fn floor_to_i32(x: f32) -> i32 {
    let truncated = x as i32;
    if (truncated as f32) > x {
        truncated - 1
    } else {
        truncated
    }
}

/// A cell key packed into one integer (for sorting and hashing).
pub(crate) fn pack(key: CellKey) -> u64 {
    let field = |v: i32| ((i64::from(v) + KEY_OFFSET).clamp(0, (1 << KEY_BITS) - 1)) as u64;
    (field(key[0]) << (2 * KEY_BITS)) | (field(key[1]) << KEY_BITS) | field(key[2])
}

impl Cells {
    /// Bins `points` into cubes of `side` metres (a counting sort: one hash lookup per point).
    pub fn new(points: &[[f32; 3]], side: f32) -> Cells {
        let mut index: FxHashMap<u64, usize> = FxHashMap::default();
        let mut keys: Vec<CellKey> = Vec::new();
        let mut counts: Vec<usize> = Vec::new();
        let cell_of_point: Vec<usize> = points
            .iter()
            .map(|p| {
                let key = cell_key(p, side);
                let cell = *index.entry(pack(key)).or_insert_with(|| {
                    keys.push(key);
                    counts.push(0);
                    keys.len() - 1
                });
                counts[cell] += 1;
                cell
            })
            .collect();
        let mut next: Vec<usize> = Vec::with_capacity(counts.len());
        let mut total = 0;
        for &c in &counts {
            next.push(total);
            total += c;
        }
        let starts = next.clone();
        let mut order = vec![0u32; points.len()];
        for (i, &cell) in cell_of_point.iter().enumerate() {
            order[next[cell]] = i as u32;
            next[cell] += 1;
        }
        let sorted: Vec<[f32; 3]> = order.iter().map(|&i| points[i as usize]).collect();
        let cells = (keys.into_iter().zip(starts).zip(counts))
            .map(|((key, start), count)| {
                let end = start + count;
                let bounds = Aabb::from_points(sorted[start..end].iter().map(glam_vec));
                Cell {
                    key,
                    start,
                    end,
                    bounds,
                }
            })
            .collect();
        Cells {
            order,
            sorted,
            cells,
            index,
        }
    }

    /// The points of a cell.
    pub fn points(&self, cell: &Cell) -> &[[f32; 3]] {
        &self.sorted[cell.start..cell.end]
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
