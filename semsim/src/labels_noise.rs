//! "Predicted" labels: ground truth corrupted the way a single-scan segmentation network
//! (RangeNet++) errs, to emulate the paper's RN rows (Ours-RN, SGPR-RN).
//!
//! Three kinds of error, all seeded:
//! - region confusions: each class inside each `region_size` voxel flips, with a per-class
//!   probability, to a class it is commonly confused with (terrain/vegetation,
//!   sidewalk/road/parking, fence/building, trunk/pole, car/truck, ...);
//! - boundary bleeding: near a label change along a beam, labels spill over a few points;
//! - salt noise on single points.
//!
//! Like the network, the predictions have no instance ids and no moving classes.

use crate::classes::class;
use crate::noise::{Dice, cell_hash, mix};
use semgraph::Label;

/// Options of [`predict_labels`].
#[derive(Clone, Debug, PartialEq)]
pub struct PredictionConfig {
    /// Seed of the corruption (use a different one per frame).
    pub seed: u64,
    /// Side of the voxels in which a class flips as a whole (metres).
    pub region_size: f32,
    /// Multiplies every class's flip probability.
    pub confusion: f32,
    /// How many points along a beam a label can bleed over a boundary.
    pub bleed_width: usize,
    /// Probability of bleeding at each of those points.
    pub bleed: f32,
    /// Probability that a single point takes a confused class.
    pub salt: f32,
}

impl Default for PredictionConfig {
    /// Calibrated to about 50% mIoU on simulated scans (RangeNet++ reports 52%).
    fn default() -> Self {
        PredictionConfig {
            seed: 0,
            region_size: 4.0,
            confusion: 1.0,
            bleed_width: 3,
            bleed: 0.5,
            salt: 0.04,
        }
    }
}

/// The static class of a raw id (the network does not see motion).
fn static_class(c: u16) -> u16 {
    match c {
        class::MOVING_CAR => class::CAR,
        class::MOVING_PERSON => class::PERSON,
        class::MOVING_TRUCK => class::TRUCK,
        class::MOVING_OTHER_VEHICLE => class::OTHER_VEHICLE,
        class::LANE_MARKING => class::ROAD,
        c => c,
    }
}

/// Probability that a region of a class is mistaken, and what for.
fn confusions(c: u16) -> (f32, &'static [u16]) {
    use class::*;
    match c {
        CAR => (0.05, &[TRUCK, OTHER_VEHICLE]),
        TRUCK => (0.6, &[CAR, OTHER_VEHICLE]),
        OTHER_VEHICLE => (0.6, &[TRUCK, CAR]),
        PERSON => (0.5, &[0, POLE]),
        ROAD => (0.03, &[PARKING, SIDEWALK]),
        PARKING => (0.35, &[ROAD, SIDEWALK]),
        SIDEWALK => (0.15, &[ROAD, TERRAIN, PARKING]),
        OTHER_GROUND => (0.6, &[SIDEWALK, TERRAIN, ROAD]),
        BUILDING => (0.06, &[FENCE, VEGETATION]),
        FENCE => (0.35, &[BUILDING, VEGETATION]),
        VEGETATION => (0.1, &[TERRAIN, TRUNK, BUILDING]),
        TRUNK => (0.3, &[VEGETATION, POLE]),
        TERRAIN => (0.2, &[VEGETATION, SIDEWALK]),
        POLE => (0.35, &[TRUNK, TRAFFIC_SIGN, VEGETATION]),
        TRAFFIC_SIGN => (0.35, &[POLE, BUILDING]),
        _ => (0.0, &[]),
    }
}

/// Corrupts ground-truth `labels` of the points `xyz` (in file order, i.e. along beams).
///
/// ```
/// use semgraph::Label;
/// use semsim::{PredictionConfig, predict_labels};
/// let xyz: Vec<[f32; 3]> = (0..1000).map(|i| [i as f32 * 0.05, 0.0, 0.0]).collect();
/// let truth = vec![Label::new(252, 3); 1000]; // a moving car
/// let predicted = predict_labels(&xyz, &truth, &PredictionConfig::default());
/// assert!(predicted.iter().all(|l| l.instance() == 0 && l.semantic() != 252));
/// ```
pub fn predict_labels(xyz: &[[f32; 3]], labels: &[Label], config: &PredictionConfig) -> Vec<Label> {
    let n = labels.len().min(xyz.len());
    let truth: Vec<u16> = labels[..n]
        .iter()
        .map(|l| static_class(l.semantic()))
        .collect();
    let size = config.region_size.max(0.1);
    // Region confusions.
    let mut out: Vec<u16> = truth
        .iter()
        .zip(xyz)
        .map(|(&c, p)| {
            let (prob, to) = confusions(c);
            if to.is_empty() {
                return c;
            }
            let key = |v: f32| (v / size).floor() as i64;
            let h = cell_hash(
                config.seed ^ mix(u64::from(c)),
                key(p[2]) as u64,
                key(p[0]),
                key(p[1]),
            );
            let mut dice = Dice::new(h);
            if dice.chance(prob * config.confusion) {
                to[(dice.next_u64() % to.len() as u64) as usize]
            } else {
                c
            }
        })
        .collect();
    // Boundary bleeding along the beam, from the original labels.
    let mut dice = Dice::new(config.seed ^ 0xb1eed);
    let near = |a: usize, b: usize| {
        let (p, q) = (xyz[a], xyz[b]);
        (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2) < 1.0
    };
    for i in 1..n {
        if truth[i] == truth[i - 1] || !near(i, i - 1) {
            continue;
        }
        // Bleed the left label rightwards or the right label leftwards.
        let right = dice.chance(0.5);
        for k in 0..config.bleed_width {
            let (src, dst) = if right {
                (i - 1, i + k)
            } else {
                match (i - 1).checked_sub(k) {
                    Some(d) => (i, d),
                    None => break,
                }
            };
            if dst >= n || !dice.chance(config.bleed) {
                break;
            }
            out[dst] = truth[src];
        }
    }
    // Salt noise.
    for o in out.iter_mut() {
        if dice.chance(config.salt) {
            let (_, to) = confusions(*o);
            if !to.is_empty() {
                *o = to[(dice.next_u64() % to.len() as u64) as usize];
            }
        }
    }
    out.into_iter().map(|c| Label::new(c, 0)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn predictions_are_seeded() {
        let xyz: Vec<[f32; 3]> = (0..5000)
            .map(|i| [(i % 100) as f32 * 0.3, (i / 100) as f32 * 0.3, 0.0])
            .collect();
        let truth: Vec<Label> = (0..5000)
            .map(|i| Label::new(if i % 7 < 3 { 72 } else { 70 }, 0))
            .collect();
        let cfg = PredictionConfig::default();
        let a = predict_labels(&xyz, &truth, &cfg);
        assert_eq!(a, predict_labels(&xyz, &truth, &cfg));
        let other = PredictionConfig { seed: 9, ..cfg };
        assert_ne!(a, predict_labels(&xyz, &truth, &other));
        let wrong = a
            .iter()
            .zip(&truth)
            .filter(|(p, t)| p.semantic() != t.semantic());
        let frac = wrong.count() as f32 / 5000.0;
        assert!((0.02..0.6).contains(&frac), "{frac}");
    }
}
