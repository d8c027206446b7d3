//! What comes back from a hit: whether the pulse is detected, the measured range and the
//! remission. Off, the sensor is the simple one (a constant dropout growing linearly with
//! range, constant range noise, remission drawn per class); on, both follow the signal.
//!
//! The signal is the lidar equation's `S = rho cos(theta)^k / R^2` of a target of diffuse
//! reflectance `rho` seen at incidence `theta` and range `R` (Kashani et al. 2015, A Review
//! of LIDAR Radiometric Processing, Sensors 15(11); `k = 1` for a Lambertian surface); a
//! return is detected when `S` clears a threshold, so rays drop at grazing incidence, on
//! dark paint and glass, and towards the end of the range.

use crate::classes::class;
use crate::lidar::LidarConfig;
use crate::noise::Dice;
use serde::{Deserialize, Serialize};

/// Ray drop and range noise that follow the signal.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RayDrop {
    /// Whether drop and noise follow the signal; off: the sensor's `dropout`,
    /// `far_dropout` and constant `range_noise`.
    pub enabled: bool,
    /// Range (metres) at which an 80% reflective target at normal incidence is at the
    /// detection threshold: 120 m, the HDL-64E datasheet's range for cars and foliage (its
    /// 50 m for pavement then follows from the lidar equation within 20%).
    pub range_at_80_percent: f32,
    /// Exponent `k` of the incidence cosine in the signal. Assumed: 0.5. Rough surfaces
    /// such as asphalt backscatter more at grazing incidence than a Lambertian surface
    /// (`k = 1`); with `k = 1` and the datasheet's threshold, pavement seen from 1.73 m
    /// would vanish beyond about 15 m, where KITTI scans still show ground rings.
    pub incidence_exponent: f32,
    /// Spread of the detection threshold, as the standard deviation of `ln S` over which
    /// detection goes from unlikely to likely. Assumed: 0.3 (a soft threshold of about
    /// 30% in signal).
    pub threshold_spread: f32,
    /// Standard deviation of the range noise at the detection threshold (metres); it falls
    /// as `1 / sqrt(S)` (shot-noise-limited timing) down to the sensor's `range_noise`.
    /// Assumed: 0.06 m, three times the datasheet's 2 cm.
    pub noise_at_threshold: f32,
}

impl Default for RayDrop {
    fn default() -> Self {
        RayDrop {
            enabled: true,
            range_at_80_percent: 120.0,
            incidence_exponent: 0.5,
            threshold_spread: 0.3,
            noise_at_threshold: 0.06,
        }
    }
}

impl RayDrop {
    /// The detection threshold on `S`.
    fn threshold(&self) -> f32 {
        0.8 / (self.range_at_80_percent * self.range_at_80_percent)
    }

    /// The signal of a hit of reflectance `rho` at incidence cosine `cos` and range `r`.
    fn signal(&self, rho: f32, cos: f32, r: f32) -> f32 {
        rho * power(cos.max(0.0), self.incidence_exponent) / (r * r).max(1e-6)
    }

    /// Probability that a hit of reflectance `rho` at incidence cosine `cos` and range `r` is
    /// detected (before the sensor's constant `dropout`).
    pub fn detection_probability(&self, rho: f32, cos: f32, r: f32) -> f32 {
        let s = self.signal(rho, cos, r);
        if s <= 0.0 {
            return 0.0;
        }
        normal_cdf((s / self.threshold()).ln() / self.threshold_spread.max(1e-6))
    }

    /// Range noise (standard deviation, metres) of a detected hit.
    fn noise(&self, base: f32, rho: f32, cos: f32, r: f32) -> f32 {
        let s = self.signal(rho, cos, r).max(1e-12);
        base.max(self.noise_at_threshold * (self.threshold() / s).sqrt().min(1.0))
    }
}

/// Remission that follows incidence and range.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Remission {
    /// Whether remission is `rho cos(theta)^k (R0 / R)^gamma`; off: drawn per class.
    pub physical: bool,
    /// Exponent `k` of the incidence cosine: 0.5, as [`RayDrop::incidence_exponent`].
    pub incidence_exponent: f32,
    /// Reference range `R0` (metres). Assumed: 20 m.
    pub reference_range: f32,
    /// Range exponent `gamma`. Assumed: 1, between an intensity the sensor fully
    /// compensates for range (0) and the raw lidar equation (2): KITTI's remission falls
    /// with range and incidence (Viswanath et al. 2024, Reflectivity Is All You Need,
    /// arXiv 2403.13188, calibrate both out of SemanticKITTI).
    pub range_exponent: f32,
    /// Relative standard deviation of the remission. Assumed: 0.1.
    pub noise: f32,
}

impl Default for Remission {
    fn default() -> Self {
        Remission {
            physical: true,
            incidence_exponent: 0.5,
            reference_range: 20.0,
            range_exponent: 1.0,
            noise: 0.1,
        }
    }
}

/// What the sensor reports for a hit: range and remission; `None` when the return is lost.
pub(crate) fn measure(
    lidar: &LidarConfig,
    semantic: u16,
    rho: f32,
    cos: f32,
    t: f32,
    dice: &mut Dice,
) -> Option<(f32, f32)> {
    let drop = &lidar.ray_drop;
    let (lost, sigma) = if drop.enabled {
        let p = drop.detection_probability(rho, cos, t);
        (
            dice.chance(lidar.dropout) || !dice.chance(p),
            drop.noise(lidar.range_noise, rho, cos, t),
        )
    } else {
        let p = lidar.dropout + lidar.far_dropout * t / lidar.max_range;
        (dice.chance(p), lidar.range_noise)
    };
    if lost {
        return None;
    }
    let range = t + sigma * dice.normal();
    if range < lidar.min_range || range > lidar.max_range {
        return None;
    }
    let rem = &lidar.remission;
    let remission = if rem.physical {
        let falloff = power(rem.reference_range / t.max(1e-3), rem.range_exponent);
        let incidence = power(cos.max(0.0), rem.incidence_exponent);
        rho * incidence * falloff * (1.0 + rem.noise * dice.normal())
    } else {
        let (mean, spread) = class::remission(semantic);
        mean + spread * dice.normal()
    };
    Some((range, remission.clamp(0.0, 1.0)))
}

/// `x^k` for `x >= 0`, without `powf` for the exponents the defaults use.
fn power(x: f32, k: f32) -> f32 {
    if k == 1.0 {
        x
    } else if k == 0.5 {
        x.sqrt()
    } else if k == 0.0 {
        1.0
    } else {
        x.powf(k)
    }
}

/// The standard normal distribution function (Abramowitz and Stegun 7.1.26 for erf,
/// absolute error below 1.5e-7).
fn normal_cdf(x: f32) -> f32 {
    let z = x / std::f32::consts::SQRT_2;
    if z.abs() > 6.0 {
        return if z > 0.0 { 1.0 } else { 0.0 };
    }
    let t = 1.0 / (1.0 + 0.327_591_1 * z.abs());
    let poly = t
        * (0.254_829_6
            + t * (-0.284_496_74 + t * (1.421_413_7 + t * (-1.453_152 + t * 1.061_405_4))));
    let erf = 1.0 - poly * (-z * z).exp();
    let erf = if z >= 0.0 { erf } else { -erf };
    0.5 * (1.0 + erf)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_normal_cdf_has_its_known_values() {
        assert!((normal_cdf(0.0) - 0.5).abs() < 1e-6);
        assert!((normal_cdf(1.0) - 0.841_344_7).abs() < 1e-6);
        assert!((normal_cdf(-1.96) - 0.024_997_9).abs() < 1e-6);
    }

    #[test]
    fn detection_follows_the_datasheet() {
        let d = RayDrop::default();
        // An 80% target at normal incidence is at the threshold at 120 m.
        assert!((d.detection_probability(0.8, 1.0, 120.0) - 0.5).abs() < 1e-3);
        // Pavement (10%) at 50 m: the datasheet's figure, within the threshold's spread.
        let p = d.detection_probability(0.1, 1.0, 50.0);
        assert!((0.1..0.6).contains(&p), "{p}");
        // Near and bright: always; glass far away or grazing: almost never.
        assert!(d.detection_probability(0.5, 1.0, 10.0) > 0.999);
        assert!(d.detection_probability(0.02, 1.0, 40.0) < 0.01);
        assert!(d.detection_probability(0.3, 0.001, 30.0) < 0.01);
    }
}
