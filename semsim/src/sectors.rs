//! Azimuth sectors: the index a scan's rays are cast through. Seen from the sensor, every
//! primitive covers a range of azimuths; each sector lists the primitives that reach into it,
//! nearest first, with their height range. A ray only visits its own sector's list, skips
//! entries it passes over or under, and stops at the first entry farther than its best hit.
//!
//! A spinning LiDAR's rays all start near one point (the sensor moves a little during a
//! sweep), so the lists are built for rays starting within `SLACK` metres of the scene's
//! centre, and widened by that much.

use parry3d::bounding_volume::Aabb;

/// Sectors in a revolution.
const SECTORS: usize = 1024;
/// Rays may start this far (metres, horizontally) from the centre: a sweep at 20 m/s moves
/// the sensor 2 m.
pub(crate) const SLACK: f32 = 2.0;

/// One primitive in a sector.
#[derive(Clone, Copy, Debug)]
struct Entry {
    /// Horizontal distance from any allowed ray origin to the primitive's box: at least.
    near: f32,
    /// ... and at most.
    far: f32,
    /// Height range of the box.
    z: [f32; 2],
    /// The primitive.
    index: u32,
}

/// The primitives of a scene by sector.
#[derive(Clone, Debug, Default)]
pub(crate) struct Sectors {
    centre: [f32; 2],
    /// `entries[offsets[s]..offsets[s + 1]]` are sector `s`'s, nearest first.
    offsets: Vec<u32>,
    entries: Vec<Entry>,
}

/// The sector of azimuth `phi` (radians).
fn sector_of(phi: f32) -> usize {
    let f = (phi + std::f32::consts::PI) / std::f32::consts::TAU;
    ((f * SECTORS as f32) as isize).rem_euclid(SECTORS as isize) as usize
}

/// `atan2(y, x)` to within about 1e-5 radians (an odd minimax polynomial of `atan` on
/// `[-1, 1]`, Abramowitz and Stegun 4.4.49's form), without a call into libm.
fn approx_atan2(y: f32, x: f32) -> f32 {
    use std::f32::consts::{FRAC_PI_2, PI};
    let (ax, ay) = (x.abs(), y.abs());
    let (num, den) = if ay > ax { (ax, ay) } else { (ay, ax) };
    if den == 0.0 {
        return y.atan2(x);
    }
    let t = num / den;
    let t2 = t * t;
    let mut a = t
        * (0.999_977_26
            + t2 * (-0.332_623_47
                + t2 * (0.193_543_46
                    + t2 * (-0.116_432_87 + t2 * (0.052_653_32 - 0.011_721_2 * t2)))));
    if ay > ax {
        a = FRAC_PI_2 - a;
    }
    if x < 0.0 {
        a = PI - a;
    }
    if y < 0.0 { -a } else { a }
}

/// How far (radians) [`approx_atan2`] may be from `atan2`, with a margin.
const APPROX_ATAN_GUARD: f32 = 1e-4;

/// The sector of the horizontal direction `(x, y)`: from the approximate angle, or from the
/// exact one when the approximation lies within its error of a sector border (so the
/// answer is always the exact angle's sector).
fn sector_of_direction(x: f32, y: f32) -> usize {
    let phi = approx_atan2(y, x);
    let f = (phi + std::f32::consts::PI) / std::f32::consts::TAU * SECTORS as f32;
    let frac = f - f.floor();
    let guard = APPROX_ATAN_GUARD / std::f32::consts::TAU * SECTORS as f32;
    if frac < guard || frac > 1.0 - guard {
        sector_of(y.atan2(x))
    } else {
        sector_of(phi)
    }
}

/// `a` wrapped into `(-pi, pi]`.
fn wrap(a: f32) -> f32 {
    let t = (a + std::f32::consts::PI).rem_euclid(std::f32::consts::TAU);
    t - std::f32::consts::PI
}

impl Sectors {
    /// The sectors of boxes `aabbs` seen from `centre`.
    pub(crate) fn new(centre: [f32; 2], aabbs: &[Aabb]) -> Sectors {
        let mut spans: Vec<(usize, usize, Entry)> = Vec::with_capacity(aabbs.len());
        for (index, b) in aabbs.iter().enumerate() {
            let (x0, x1) = (b.mins.x - centre[0], b.maxs.x - centre[0]);
            let (y0, y1) = (b.mins.y - centre[1], b.maxs.y - centre[1]);
            let dx = x0.max(0.0).max(-x1);
            let dy = y0.max(0.0).max(-y1);
            let near = dx.hypot(dy);
            let far = x0.abs().max(x1.abs()).hypot(y0.abs().max(y1.abs()));
            let entry = Entry {
                near: (near - SLACK).max(0.0),
                far: far + SLACK,
                z: [b.mins.z, b.maxs.z],
                index: index as u32,
            };
            if near <= SLACK {
                spans.push((0, SECTORS, entry));
                continue;
            }
            let mid = (0.5 * (y0 + y1)).atan2(0.5 * (x0 + x1));
            let (mut lo, mut hi) = (0.0f32, 0.0f32);
            for (x, y) in [(x0, y0), (x1, y0), (x0, y1), (x1, y1)] {
                let d = wrap(y.atan2(x) - mid);
                lo = lo.min(d);
                hi = hi.max(d);
            }
            let pad = (SLACK / near).min(1.0).asin();
            let (lo, hi) = (mid + lo - pad, mid + hi + pad);
            if hi - lo >= std::f32::consts::PI {
                spans.push((0, SECTORS, entry));
                continue;
            }
            let first = sector_of(lo);
            let count = (sector_of(hi) + SECTORS - first) % SECTORS + 1;
            spans.push((first, count, entry));
        }
        let mut counts = vec![0u32; SECTORS + 1];
        for &(first, count, _) in &spans {
            for k in 0..count {
                counts[(first + k) % SECTORS + 1] += 1;
            }
        }
        for s in 0..SECTORS {
            counts[s + 1] += counts[s];
        }
        let offsets = counts;
        let mut fill: Vec<u32> = offsets[..SECTORS].to_vec();
        let blank = Entry {
            near: 0.0,
            far: 0.0,
            z: [0.0; 2],
            index: 0,
        };
        let mut entries = vec![blank; offsets[SECTORS] as usize];
        for &(first, count, entry) in &spans {
            for k in 0..count {
                let s = (first + k) % SECTORS;
                entries[fill[s] as usize] = entry;
                fill[s] += 1;
            }
        }
        for s in 0..SECTORS {
            entries[offsets[s] as usize..offsets[s + 1] as usize]
                .sort_unstable_by(|a, b| a.near.total_cmp(&b.near).then(a.index.cmp(&b.index)));
        }
        Sectors {
            centre,
            offsets,
            entries,
        }
    }

    /// Visits, nearest first, the primitives the ray `o + t d` (unit `d`) may hit before
    /// `bound`: `test(index, best)` answers the ray parameter of a hit on primitive `index`
    /// closer than `best`, and the nearest hit is returned. Rays starting farther than
    /// [`SLACK`] from the centre, or nearly vertical ones, visit every primitive.
    pub(crate) fn cast(
        &self,
        o: [f32; 3],
        d: [f32; 3],
        bound: f32,
        count: usize,
        mut test: impl FnMut(usize, f32) -> Option<f32>,
    ) -> Option<(usize, f32)> {
        let mut best = bound;
        let mut found = None;
        let h = (d[0] * d[0] + d[1] * d[1]).sqrt();
        let (ox, oy) = (o[0] - self.centre[0], o[1] - self.centre[1]);
        let off = (ox * ox + oy * oy).sqrt();
        if h < 1e-3 || off > SLACK {
            for i in 0..count {
                if let Some(t) = test(i, best).filter(|&t| t < best) {
                    best = t;
                    found = Some((i, t));
                }
            }
            return found;
        }
        let s = sector_of_direction(d[0], d[1]);
        let slope = d[2] / h;
        for e in &self.entries[self.offsets[s] as usize..self.offsets[s + 1] as usize] {
            if e.near >= best * h {
                break;
            }
            let (za, zb) = (o[2] + slope * e.near, o[2] + slope * e.far);
            if za.max(zb) < e.z[0] || za.min(zb) > e.z[1] {
                continue;
            }
            if let Some(t) = test(e.index as usize, best).filter(|&t| t < best) {
                best = t;
                found = Some((e.index as usize, t));
            }
        }
        found
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use parry3d::math::Vector;

    #[test]
    fn the_approximate_angle_gives_the_exact_sector() {
        let mut worst = 0.0f32;
        for k in 0..200_000 {
            let a = k as f32 * 0.000_031_4 - 3.2;
            let r = 0.1 + (k % 7) as f32;
            let (x, y) = (r * a.cos(), r * a.sin());
            worst = worst.max((approx_atan2(y, x) - y.atan2(x)).abs());
            assert_eq!(sector_of_direction(x, y), sector_of(y.atan2(x)), "{x} {y}");
        }
        assert!(worst < APPROX_ATAN_GUARD / 4.0, "{worst}");
        for (x, y) in [
            (1.0, 0.0),
            (0.0, 1.0),
            (-1.0, 0.0),
            (0.0, -1.0),
            (-1.0, -0.0),
        ] {
            assert_eq!(sector_of_direction(x, y), sector_of(f32::atan2(y, x)));
        }
    }

    #[test]
    fn sectors_find_what_a_brute_force_search_finds() {
        // Unit boxes on a ring and a tall one near the centre, rays from points near it.
        let mut boxes: Vec<Aabb> = (0..200)
            .map(|k| {
                let a = k as f32 * 0.37;
                let r = 3.0 + (k % 17) as f32 * 4.0;
                let c = Vector::new(r * a.cos(), r * a.sin(), (k % 5) as f32);
                Aabb::new(c - Vector::splat(0.5), c + Vector::splat(0.5))
            })
            .collect();
        boxes.push(Aabb::new(
            Vector::new(0.5, 0.5, -1.0),
            Vector::new(1.5, 1.0, 9.0),
        ));
        let sectors = Sectors::new([0.2, -0.1], &boxes);
        let hit = |i: usize, o: [f32; 3], d: [f32; 3]| {
            let ray = parry3d::query::Ray::new(Vector::from(o), Vector::from(d));
            use parry3d::query::RayCast;
            boxes[i].cast_local_ray(&ray, 100.0, true)
        };
        let mut agreed = 0;
        for k in 0..3000 {
            let az = k as f32 * 0.0131;
            let el = ((k % 23) as f32 - 11.0) * 0.02;
            let d = [el.cos() * az.cos(), el.cos() * az.sin(), el.sin()];
            let o = [
                0.2 + 1.5 * (k as f32 * 0.7).cos(),
                -0.1 + 1.5 * (k as f32 * 0.3).sin(),
                1.5,
            ];
            let brute = (0..boxes.len())
                .filter_map(|i| hit(i, o, d).map(|t| (i, t)))
                .min_by(|a, b| a.1.total_cmp(&b.1));
            let fast = sectors.cast(o, d, 100.0, boxes.len(), |i, best| {
                hit(i, o, d).filter(|&t| t <= best)
            });
            assert_eq!(fast.map(|f| f.1), brute.map(|b| b.1), "ray {k}");
            agreed += usize::from(brute.is_some());
        }
        assert!(agreed > 500, "{agreed}");
    }
}
