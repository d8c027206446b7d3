//! Precision-recall curves of scored pairs, their maximum F1 score and average precision.

use serde::{Deserialize, Serialize};

/// One operating point of a precision-recall curve.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PrPoint {
    /// Pairs scoring at least this are predicted revisits.
    pub threshold: f64,
    /// True positives / predicted positives.
    pub precision: f64,
    /// True positives / actual positives.
    pub recall: f64,
}

impl PrPoint {
    /// The F1 score `2PR / (P + R)` (0 when both are 0).
    pub fn f1(&self) -> f64 {
        let s = self.precision + self.recall;
        if s > 0.0 {
            2.0 * self.precision * self.recall / s
        } else {
            0.0
        }
    }
}

/// The precision-recall curve of scored pairs: one point per distinct score, from the highest
/// threshold down.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PrCurve {
    /// Operating points by decreasing threshold.
    pub points: Vec<PrPoint>,
}

impl PrCurve {
    /// Builds the curve of `scores` against ground-truth `labels` (true: revisit). NaN scores
    /// rank lowest. Pairs with equal scores enter together (a threshold cannot split them).
    ///
    /// ```
    /// use semeval::PrCurve;
    /// let curve = PrCurve::new(&[0.9, 0.8, 0.3, 0.1], &[true, false, true, false]);
    /// assert_eq!(curve.points.len(), 4);
    /// assert!((curve.max_f1() - 0.8).abs() < 1e-12); // threshold 0.3: P = 2/3, R = 1
    /// ```
    pub fn new(scores: &[f64], labels: &[bool]) -> PrCurve {
        let mut ranked: Vec<(f64, bool)> = scores
            .iter()
            .map(|&s| if s.is_nan() { f64::NEG_INFINITY } else { s })
            .zip(labels.iter().copied())
            .collect();
        ranked.sort_by(|a, b| b.0.total_cmp(&a.0));
        let positives = ranked.iter().filter(|(_, l)| *l).count();
        let mut points = Vec::new();
        let (mut tp, mut predicted) = (0usize, 0usize);
        for (k, &(score, label)) in ranked.iter().enumerate() {
            predicted += 1;
            tp += usize::from(label);
            if ranked.get(k + 1).is_some_and(|next| next.0 == score) {
                continue;
            }
            let recall = if positives > 0 {
                tp as f64 / positives as f64
            } else {
                0.0
            };
            points.push(PrPoint {
                threshold: score,
                precision: tp as f64 / predicted as f64,
                recall,
            });
        }
        PrCurve { points }
    }

    /// The best F1 score over all thresholds (the paper's "max F1"); 0 for an empty curve.
    pub fn max_f1(&self) -> f64 {
        self.points.iter().map(PrPoint::f1).fold(0.0, f64::max)
    }

    /// The operating point of the best F1 score.
    pub fn best_point(&self) -> Option<PrPoint> {
        self.points
            .iter()
            .copied()
            .max_by(|a, b| a.f1().total_cmp(&b.f1()))
    }

    /// Average precision: the sum over points of precision times the recall gained.
    pub fn average_precision(&self) -> f64 {
        let mut previous_recall = 0.0;
        let mut ap = 0.0;
        for p in &self.points {
            ap += p.precision * (p.recall - previous_recall);
            previous_recall = p.recall;
        }
        ap
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn perfect_separation_has_f1_and_ap_one() {
        let curve = PrCurve::new(&[0.9, 0.8, 0.2, 0.1], &[true, true, false, false]);
        assert_eq!(curve.max_f1(), 1.0);
        assert_eq!(curve.average_precision(), 1.0);
        assert_eq!(curve.best_point().unwrap().threshold, 0.8);
    }

    #[test]
    fn ties_enter_together() {
        let curve = PrCurve::new(&[0.5, 0.5, 0.5, 0.5], &[true, false, true, false]);
        assert_eq!(curve.points.len(), 1);
        let p = curve.points[0];
        assert_eq!((p.precision, p.recall), (0.5, 1.0));
        assert!((curve.max_f1() - 2.0 / 3.0).abs() < 1e-12);
    }

    #[test]
    fn inverted_scores_have_low_ap() {
        let curve = PrCurve::new(&[0.1, 0.2, 0.8, 0.9], &[true, true, false, false]);
        assert!(
            curve.average_precision() < 0.5,
            "{}",
            curve.average_precision()
        );
        assert!(PrCurve::new(&[], &[]).max_f1() == 0.0);
    }
}
