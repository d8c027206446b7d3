//! The ground: a height grid interpolated from the trajectory, ray-cast analytically
//! (never part of the BVH).

/// Cell side of the height grid (metres).
const CELL: f32 = 4.0;

/// A bilinear height grid covering the trajectory and a margin.
#[derive(Clone, Debug)]
pub(crate) struct Ground {
    origin: [f32; 2],
    nx: usize,
    ny: usize,
    heights: Vec<f32>,
    fallback: f32,
}

impl Ground {
    /// Heights over the bounding box of `samples` (x, y, ground height) grown by `margin`
    /// metres: `near(x, y)` where it answers (the path's height at its nearest point), else
    /// the height of the nearest sample.
    pub(crate) fn new(
        samples: &[[f32; 3]],
        margin: f32,
        near: impl Fn(f32, f32) -> Option<f32>,
    ) -> Ground {
        if samples.is_empty() {
            return Ground {
                origin: [0.0; 2],
                nx: 0,
                ny: 0,
                heights: Vec::new(),
                fallback: 0.0,
            };
        }
        let (mut lo, mut hi) = ([f32::MAX; 2], [f32::MIN; 2]);
        for p in samples {
            for k in 0..2 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        let origin = [lo[0] - margin, lo[1] - margin];
        let nx = ((hi[0] - lo[0] + 2.0 * margin) / CELL).ceil() as usize + 2;
        let ny = ((hi[1] - lo[1] + 2.0 * margin) / CELL).ceil() as usize + 2;
        let fallback = samples.iter().map(|p| p[2]).sum::<f32>() / samples.len() as f32;
        // Bucket the samples on a coarse grid for nearest-sample search.
        let coarse = 16.0;
        let key = |x: f32, y: f32| {
            (
                ((x - origin[0]) / coarse).floor() as i64,
                ((y - origin[1]) / coarse).floor() as i64,
            )
        };
        let mut buckets: rustc_hash::FxHashMap<(i64, i64), Vec<u32>> = Default::default();
        for (i, p) in samples.iter().enumerate() {
            buckets.entry(key(p[0], p[1])).or_default().push(i as u32);
        }
        let max_ring = (margin / coarse).ceil() as i64 + 2;
        let mut heights = vec![fallback; nx * ny];
        for j in 0..ny {
            for i in 0..nx {
                let (x, y) = (origin[0] + i as f32 * CELL, origin[1] + j as f32 * CELL);
                if let Some(h) = near(x, y) {
                    heights[j * nx + i] = h;
                    continue;
                }
                let (cx, cy) = key(x, y);
                let mut best: Option<(f32, f32)> = None;
                let mut found_ring = None;
                for r in 0..=max_ring {
                    if found_ring.is_some_and(|f| r > f + 1) {
                        break;
                    }
                    for bx in cx - r..=cx + r {
                        for by in cy - r..=cy + r {
                            if (bx - cx).abs() != r && (by - cy).abs() != r {
                                continue;
                            }
                            for &s in buckets.get(&(bx, by)).into_iter().flatten() {
                                let p = samples[s as usize];
                                let d = (p[0] - x).powi(2) + (p[1] - y).powi(2);
                                if best.is_none_or(|(bd, _)| d < bd) {
                                    best = Some((d, p[2]));
                                    found_ring.get_or_insert(r);
                                }
                            }
                        }
                    }
                }
                if let Some((_, h)) = best {
                    heights[j * nx + i] = h;
                }
            }
        }
        Ground {
            origin,
            nx,
            ny,
            heights,
            fallback,
        }
    }

    /// Ground height at `(x, y)`.
    pub(crate) fn height(&self, x: f32, y: f32) -> f32 {
        if self.nx < 2 || self.ny < 2 {
            return self.fallback;
        }
        let fx = ((x - self.origin[0]) / CELL).clamp(0.0, (self.nx - 1) as f32 - 1e-3);
        let fy = ((y - self.origin[1]) / CELL).clamp(0.0, (self.ny - 1) as f32 - 1e-3);
        let (i, j) = (fx as usize, fy as usize);
        let (tx, ty) = (fx - i as f32, fy - j as f32);
        let h = |i: usize, j: usize| self.heights[j * self.nx + i];
        let a = h(i, j) + (h(i + 1, j) - h(i, j)) * tx;
        let b = h(i, j + 1) + (h(i + 1, j + 1) - h(i, j + 1)) * tx;
        a + (b - a) * ty
    }

    /// First intersection of the ray `o + t d` with the ground within `max_t`, and whether
    /// it converged (the last step moved it less than 1 cm).
    ///
    /// Intersects the plane at the height under the sensor, then refines with the height
    /// under the hit point (fixed-point iterations, exact on flat ground).
    pub(crate) fn cast(&self, o: [f32; 3], d: [f32; 3], max_t: f32) -> Option<(f32, bool)> {
        if d[2] > -1e-4 {
            return None;
        }
        let mut h = self.height(o[0], o[1]);
        let mut t = (h - o[2]) / d[2];
        let mut step = f32::INFINITY;
        for _ in 0..3 {
            if !(0.0..=max_t * 1.2).contains(&t) {
                return None;
            }
            h = self.height(o[0] + t * d[0], o[1] + t * d[1]);
            let next = (h - o[2]) / d[2];
            step = (next - t).abs();
            t = next;
            if step < 0.001 {
                break;
            }
        }
        (t > 0.0 && t <= max_t).then_some((t, step < 0.01))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flat_ground_is_hit_exactly() {
        let samples: Vec<[f32; 3]> = (0..50).map(|i| [i as f32 * 2.0, 0.0, -1.73]).collect();
        let g = Ground::new(&samples, 50.0, |_, _| None);
        assert!((g.height(30.0, 20.0) + 1.73).abs() < 1e-5);
        let d = [0.8f32, 0.0, -0.6];
        let (t, converged) = g.cast([10.0, 0.0, 0.0], d, 100.0).unwrap();
        assert!(converged);
        assert!((t * 0.6 - 1.73).abs() < 1e-4, "{t}");
        assert!(g.cast([10.0, 0.0, 0.0], [1.0, 0.0, 0.0], 100.0).is_none());
    }

    #[test]
    fn heights_follow_a_slope() {
        let samples: Vec<[f32; 3]> = (0..100)
            .map(|i| [i as f32 * 2.0, 0.0, i as f32 * 0.1])
            .collect();
        let g = Ground::new(&samples, 40.0, |_, _| None);
        assert!((g.height(100.0, 10.0) - 5.0).abs() < 0.3);
        let d = [0.0f32, 0.6, -0.8];
        let o = [100.0, 0.0, 7.0];
        let (t, _) = g.cast(o, d, 100.0).unwrap();
        let z = o[2] + t * d[2];
        assert!((z - g.height(o[0], o[1] + t * d[1])).abs() < 0.05);
    }
}
