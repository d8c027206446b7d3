//! Voxel-grid downsampling: one point per occupied cube, the centroid of its points.

use rustc_hash::FxHashMap;
use std::hash::Hash;

/// The integer cell of `p` in a grid of `voxel`-metre cubes.
pub fn voxel_key(p: &[f32; 3], voxel: f32) -> [i32; 3] {
    [
        (p[0] / voxel).floor() as i32,
        (p[1] / voxel).floor() as i32,
        (p[2] / voxel).floor() as i32,
    ]
}

/// One point per occupied (voxel, tag) cell of `points`, the centroid of its points (summed
/// in f64), with its tag, in the order the cells were first met. The tag keeps apart points
/// that share a cube but must not be averaged (a semantic label; `()` for none).
pub fn voxel_centroids<T: Copy + Eq + Hash>(
    points: impl IntoIterator<Item = ([f32; 3], T)>,
    voxel: f32,
) -> Vec<([f32; 3], T)> {
    let mut cells: FxHashMap<([i32; 3], T), usize> = FxHashMap::default();
    let mut sums: Vec<([f64; 3], u32, T)> = Vec::new();
    for (p, tag) in points {
        let slot = *cells.entry((voxel_key(&p, voxel), tag)).or_insert_with(|| {
            sums.push(([0.0; 3], 0, tag));
            sums.len() - 1
        });
        let (sum, count, _) = &mut sums[slot];
        for (s, v) in sum.iter_mut().zip(p) {
            *s += f64::from(v);
        }
        *count += 1;
    }
    sums.into_iter()
        .map(|(sum, count, tag)| {
            let n = f64::from(count);
            let mean = sum.map(|s| (s / n) as f32);
            (mean, tag)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn centroids_average_per_cell_and_tag_in_first_met_order() {
        let points = [
            ([0.1, 0.1, 0.1], 3u8),
            ([0.3, 0.3, 0.3], 3),
            ([0.2, 0.2, 0.2], 4),
            ([1.5, 0.0, 0.0], 3),
            ([-0.5, 0.0, 0.0], 3),
        ];
        let down = voxel_centroids(points, 1.0);
        let tags: Vec<u8> = down.iter().map(|(_, t)| *t).collect();
        assert_eq!(tags, vec![3, 4, 3, 3]);
        assert!((down[0].0[0] - 0.2).abs() < 1e-6);
        assert_eq!(
            down[3].0,
            [-0.5, 0.0, 0.0],
            "floor, not truncation, below zero"
        );
    }
}
