//! Deterministic hashing and value noise of world positions.
//!
//! Everything the world holds is a function of world coordinates and the seed, never of a
//! frame index, so a place is the same on every visit.

/// SplitMix64 finaliser: a well-mixed 64-bit hash of `x`.
pub(crate) fn mix(mut x: u64) -> u64 {
    x = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    x = (x ^ (x >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    x ^ (x >> 31)
}

/// Hash of a seed, a layer tag and an integer cell.
pub(crate) fn cell_hash(seed: u64, layer: u64, ix: i64, iy: i64) -> u64 {
    mix(mix(mix(seed ^ layer.wrapping_mul(0x1000_0000_01b3)) ^ ix as u64) ^ iy as u64)
}

/// A small deterministic generator of uniform numbers, seeded by a hash.
#[derive(Clone, Debug)]
pub(crate) struct Dice(u64);

impl Dice {
    /// A generator for one cell of one layer.
    pub(crate) fn for_cell(seed: u64, layer: u64, ix: i64, iy: i64) -> Dice {
        Dice(cell_hash(seed, layer, ix, iy))
    }

    /// A generator from any hash.
    pub(crate) fn new(state: u64) -> Dice {
        Dice(mix(state))
    }

    /// The next raw 64 bits.
    pub(crate) fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        mix(self.0)
    }

    /// Uniform in `[0, 1)`.
    pub(crate) fn unit(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }

    /// Uniform in `[lo, hi)`.
    pub(crate) fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.unit()
    }

    /// True with probability `p`.
    pub(crate) fn chance(&mut self, p: f32) -> bool {
        self.unit() < p
    }

    /// A standard normal sample (Box-Muller).
    pub(crate) fn normal(&mut self) -> f32 {
        let u1 = self.unit().max(1e-7);
        let u2 = self.unit();
        (-2.0 * u1.ln()).sqrt() * (std::f32::consts::TAU * u2).cos()
    }
}

/// `x` rounded down to an integer (without a call into libm, which `f32::floor` makes on
/// x86-64 without SSE4.1).
pub(crate) fn floor_i(x: f32) -> i64 {
    let i = x as i64;
    if (i as f32) > x { i - 1 } else { i }
}

/// Smooth value noise in `[0, 1)` at world position `(x, y)`, with features of about
/// `scale` metres.
pub(crate) fn value_noise(seed: u64, layer: u64, x: f32, y: f32, scale: f32) -> f32 {
    let (fx, fy) = (x / scale, y / scale);
    let (ix, iy) = (floor_i(fx), floor_i(fy));
    let (tx, ty) = (fx - ix as f32, fy - iy as f32);
    let smooth = |t: f32| t * t * (3.0 - 2.0 * t);
    let (sx, sy) = (smooth(tx), smooth(ty));
    // One hash of seed and layer, then one mix per corner.
    let base = mix(seed ^ layer.wrapping_mul(0x1000_0000_01b3));
    let corner = |dx: i64, dy: i64| {
        let (cx, cy) = ((ix + dx) as u64, (iy + dy) as u64);
        let h = mix(base
            ^ cx.wrapping_mul(0x9e37_79b9_7f4a_7c15)
            ^ cy.wrapping_mul(0xc2b2_ae3d_27d4_eb4f));
        (h >> 40) as f32 / (1u64 << 24) as f32
    };
    let a = corner(0, 0) + (corner(1, 0) - corner(0, 0)) * sx;
    let b = corner(0, 1) + (corner(1, 1) - corner(0, 1)) * sx;
    a + (b - a) * sy
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dice_is_deterministic_and_uniform() {
        let mut a = Dice::for_cell(7, 1, -3, 4);
        let mut b = Dice::for_cell(7, 1, -3, 4);
        let xs: Vec<f32> = (0..1000).map(|_| a.unit()).collect();
        let ys: Vec<f32> = (0..1000).map(|_| b.unit()).collect();
        assert_eq!(xs, ys);
        let mean = xs.iter().sum::<f32>() / 1000.0;
        assert!((mean - 0.5).abs() < 0.05, "{mean}");
        assert!(xs.iter().all(|&x| (0.0..1.0).contains(&x)));
        assert_ne!(Dice::for_cell(7, 1, -3, 5).unit(), xs[0]);
    }

    #[test]
    fn floor_rounds_down() {
        for (x, f) in [
            (1.5f32, 1),
            (-1.5, -2),
            (-2.0, -2),
            (0.0, 0),
            (-0.1, -1),
            (3.0, 3),
        ] {
            assert_eq!(floor_i(x), f, "{x}");
        }
    }

    #[test]
    fn value_noise_is_smooth_and_bounded() {
        let mut prev = value_noise(3, 2, 0.0, 0.0, 20.0);
        for i in 1..400 {
            let v = value_noise(3, 2, i as f32 * 0.25, 0.0, 20.0);
            assert!((0.0..1.0).contains(&v));
            assert!((v - prev).abs() < 0.05, "jump at {i}");
            prev = v;
        }
    }
}
