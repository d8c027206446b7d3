//! Precision-recall curves of scored pairs: maximum F1, average precision and the area under
//! the ROC curve, all from one ranking in which pairs of equal score enter together.

use serde::{Deserialize, Serialize};

/// One operating point: every pair scoring at least `threshold` is predicted a revisit.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PrPoint {
    /// Pairs scoring at least this are predicted revisits.
    pub threshold: f64,
    /// Revisits predicted as revisits.
    pub true_positives: usize,
    /// Non-revisits predicted as revisits.
    pub false_positives: usize,
    /// True positives / predicted positives.
    pub precision: f64,
    /// True positives / actual positives (0 when there are none).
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
/// threshold down. A threshold cannot split pairs of equal score, so they enter together.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PrCurve {
    /// Revisit pairs.
    pub positives: usize,
    /// Non-revisit pairs.
    pub negatives: usize,
    /// Operating points by decreasing threshold.
    pub points: Vec<PrPoint>,
}

impl PrCurve {
    /// Builds the curve of `scores` against ground-truth `labels` (true: revisit), pair by
    /// pair; extra scores or labels beyond the shorter list are ignored. NaN scores rank
    /// lowest (validate scores first where NaN is an error, as [`crate::Evaluation`] does).
    ///
    /// ```
    /// use semeval::PrCurve;
    /// let curve = PrCurve::new(&[0.9, 0.8, 0.3, 0.1], &[true, false, true, false]);
    /// assert_eq!(curve.points.len(), 4);
    /// assert!((curve.max_f1() - 0.8).abs() < 1e-12); // threshold 0.3: P = 2/3, R = 1
    /// ```
    pub fn new(scores: &[f64], labels: &[bool]) -> PrCurve {
        let n = scores.len().min(labels.len());
        let positives = labels[..n].iter().filter(|&&l| l).count();
        Self::with_positives(scores, labels, positives)
    }

    /// Builds the curve as [`PrCurve::new`] with recall measured against `positives`
    /// instead of the true labels: for a retrieval run, where each query's best candidate
    /// is scored and labelled correct or not, and a revisit query whose candidate is wrong
    /// is a revisit missed.
    ///
    /// ```
    /// use semeval::PrCurve;
    /// // Two correct candidates of four queries, three of which are revisits.
    /// let curve = PrCurve::with_positives(&[0.9, 0.7, 0.5, 0.2], &[true, false, true, false], 3);
    /// assert_eq!(curve.points[2].recall, 2.0 / 3.0);
    /// ```
    pub fn with_positives(scores: &[f64], labels: &[bool], positives: usize) -> PrCurve {
        let mut ranked: Vec<(f64, bool)> = scores
            .iter()
            .map(|&s| if s.is_nan() { f64::NEG_INFINITY } else { s })
            .zip(labels.iter().copied())
            .collect();
        ranked.sort_by(|a, b| b.0.total_cmp(&a.0));
        let correct = ranked.iter().filter(|(_, l)| *l).count();
        let mut curve = PrCurve {
            positives,
            negatives: ranked.len() - correct,
            points: Vec::new(),
        };
        let (mut tp, mut fp) = (0usize, 0usize);
        for (k, &(score, label)) in ranked.iter().enumerate() {
            if label {
                tp += 1;
            } else {
                fp += 1;
            }
            if ranked.get(k + 1).is_some_and(|next| next.0 == score) {
                continue; // a tie: the next pair enters at the same threshold
            }
            curve.points.push(PrPoint {
                threshold: score,
                true_positives: tp,
                false_positives: fp,
                precision: tp as f64 / (tp + fp) as f64,
                recall: ratio(tp, positives),
            });
        }
        curve
    }

    /// The operating point of the best F1 score (the first, i.e. highest threshold, among
    /// equals); `None` for an empty curve.
    pub fn best_point(&self) -> Option<PrPoint> {
        let mut best: Option<PrPoint> = None;
        for p in &self.points {
            if best.is_none_or(|b| p.f1() > b.f1()) {
                best = Some(*p);
            }
        }
        best
    }

    /// The best F1 score over all thresholds (the paper's "max F1"); 0 for an empty curve.
    pub fn max_f1(&self) -> f64 {
        self.best_point().map_or(0.0, |p| p.f1())
    }

    /// The highest recall at which precision is 1 (0 when the top-scored pair is not a
    /// revisit).
    pub fn recall_at_full_precision(&self) -> f64 {
        self.points
            .iter()
            .take_while(|p| p.false_positives == 0)
            .map(|p| p.recall)
            .fold(0.0, f64::max)
    }

    /// Extended precision (Ferrarini et al., RA-L 2020; SSC's second metric): the mean of
    /// the precision at the lowest recall (the highest threshold) and the recall at
    /// precision 1. 0 for an empty curve.
    ///
    /// ```
    /// use semeval::PrCurve;
    /// // Top pair a revisit (precision 1 at recall 1/2), then a non-revisit.
    /// let curve = PrCurve::new(&[0.9, 0.8, 0.7], &[true, false, true]);
    /// assert_eq!(curve.extended_precision(), (1.0 + 0.5) / 2.0);
    /// ```
    pub fn extended_precision(&self) -> f64 {
        match self.points.first() {
            Some(first) => (first.precision + self.recall_at_full_precision()) / 2.0,
            None => 0.0,
        }
    }

    /// Average precision: the sum over points of precision times the recall gained there
    /// (the step-wise area under the curve, no interpolation).
    pub fn average_precision(&self) -> f64 {
        let mut previous_recall = 0.0;
        let mut ap = 0.0;
        for p in &self.points {
            ap += p.precision * (p.recall - previous_recall);
            previous_recall = p.recall;
        }
        ap
    }

    /// Area under the ROC curve (true-positive rate against false-positive rate, linear
    /// between points): the chance that a random revisit scores above a random non-revisit,
    /// a tie counting one half. 0.5 when either class is empty.
    pub fn roc_auc(&self) -> f64 {
        if self.positives == 0 || self.negatives == 0 {
            return 0.5;
        }
        let (mut area, mut previous_tp, mut previous_fp) = (0.0, 0usize, 0usize);
        for p in &self.points {
            let width = (p.false_positives - previous_fp) as f64;
            area += width * (p.true_positives + previous_tp) as f64 / 2.0;
            (previous_tp, previous_fp) = (p.true_positives, p.false_positives);
        }
        area / (self.positives as f64 * self.negatives as f64)
    }
}

/// `a / b`, 0 when `b` is 0.
fn ratio(a: usize, b: usize) -> f64 {
    if b > 0 { a as f64 / b as f64 } else { 0.0 }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Eight pairs, four revisits, with two groups of tied scores; the numbers below are
    /// worked out by hand.
    ///
    /// | score | labels | TP | FP | precision | recall |
    /// | 0.9 | + | 1 | 0 | 1 | 1/4 |
    /// | 0.8 | + - + | 3 | 1 | 3/4 | 3/4 |
    /// | 0.5 | + - | 4 | 2 | 2/3 | 1 |
    /// | 0.3 | - | 4 | 3 | 4/7 | 1 |
    /// | 0.1 | - | 4 | 4 | 1/2 | 1 |
    ///
    /// F1 per point: 0.4, 0.75, 0.8, 8/11, 2/3: max F1 0.8 at threshold 0.5.
    /// AP = 1 * 1/4 + 3/4 * 1/2 + 2/3 * 1/4 = 19/24.
    /// ROC AUC (Mann-Whitney, ties 1/2): positive 0.9 beats 4 negatives; each positive 0.8
    /// beats 3 and ties 1 (3.5); positive 0.5 beats 2 and ties 1 (2.5): 13.5 / 16.
    /// Splitting a tie (e.g. the revisit at 0.5 before the non-revisit) would make a point
    /// TP 4, FP 1 with F1 8/9, and change the maximum.
    const SCORES: [f64; 8] = [0.8, 0.9, 0.5, 0.8, 0.5, 0.8, 0.1, 0.3];
    const LABELS: [bool; 8] = [true, true, true, false, false, true, false, false];

    #[test]
    fn hand_computed_curve_with_ties() {
        let curve = PrCurve::new(&SCORES, &LABELS);
        let rows: Vec<(f64, usize, usize)> = curve
            .points
            .iter()
            .map(|p| (p.threshold, p.true_positives, p.false_positives))
            .collect();
        assert_eq!(
            rows,
            [
                (0.9, 1, 0),
                (0.8, 3, 1),
                (0.5, 4, 2),
                (0.3, 4, 3),
                (0.1, 4, 4)
            ]
        );
        let precision: Vec<f64> = curve.points.iter().map(|p| p.precision).collect();
        let expected = [1.0, 0.75, 2.0 / 3.0, 4.0 / 7.0, 0.5];
        for (p, e) in precision.iter().zip(expected) {
            assert!((p - e).abs() < 1e-12, "{precision:?}");
        }
        let recall: Vec<f64> = curve.points.iter().map(|p| p.recall).collect();
        assert_eq!(recall, [0.25, 0.75, 1.0, 1.0, 1.0]);
        let best = curve.best_point().unwrap();
        assert_eq!(best.threshold, 0.5);
        assert!((curve.max_f1() - 0.8).abs() < 1e-12);
        assert!((curve.average_precision() - 19.0 / 24.0).abs() < 1e-12);
        assert_eq!(curve.roc_auc(), 13.5 / 16.0);
        // Precision 1 holds at the first point only (recall 1/4); EP = (1 + 1/4) / 2.
        assert_eq!(curve.recall_at_full_precision(), 0.25);
        assert_eq!(curve.extended_precision(), 0.625);
    }

    /// EP when the top pair is wrong: the precision at the lowest recall is that of the
    /// first point, and no recall has precision 1.
    #[test]
    fn extended_precision_of_hand_computed_curves() {
        // Ranks: -, +, +, -: first point P 0 (R 0), never precision 1.
        let wrong_first = PrCurve::new(&[0.9, 0.8, 0.7, 0.1], &[false, true, true, false]);
        assert_eq!(wrong_first.recall_at_full_precision(), 0.0);
        assert_eq!(wrong_first.extended_precision(), 0.0);
        // Ranks: (+ + tied at 0.8), +, -, +: precision 1 up to recall 3/4, then 3/4 at 4/4.
        let tied = PrCurve::new(&[0.8, 0.8, 0.6, 0.5, 0.4], &[true, true, true, false, true]);
        assert_eq!(tied.recall_at_full_precision(), 0.75);
        assert_eq!(tied.extended_precision(), (1.0 + 0.75) / 2.0);
        // A tie of a revisit and a non-revisit at the top: precision 1/2 there.
        let mixed = PrCurve::new(&[0.9, 0.9, 0.2], &[true, false, true]);
        assert_eq!(mixed.extended_precision(), 0.25);
        assert_eq!(PrCurve::new(&[], &[]).extended_precision(), 0.0);
        // Recall against more positives than correct labels (a retrieval run).
        let retrieval = PrCurve::with_positives(&[0.9, 0.8], &[true, false], 4);
        assert_eq!((retrieval.positives, retrieval.negatives), (4, 1));
        assert_eq!(retrieval.recall_at_full_precision(), 0.25);
    }

    #[test]
    fn all_tied_is_one_point() {
        let curve = PrCurve::new(&[0.5; 4], &[true, false, true, false]);
        assert_eq!(curve.points.len(), 1);
        let p = curve.points[0];
        assert_eq!((p.precision, p.recall), (0.5, 1.0));
        assert!((curve.max_f1() - 2.0 / 3.0).abs() < 1e-12);
        assert_eq!(curve.average_precision(), 0.5);
        assert_eq!(curve.roc_auc(), 0.5);
    }

    #[test]
    fn perfect_and_inverted_rankings() {
        let perfect = PrCurve::new(&[0.9, 0.8, 0.2, 0.1], &[true, true, false, false]);
        assert_eq!(perfect.max_f1(), 1.0);
        assert_eq!(perfect.average_precision(), 1.0);
        assert_eq!(perfect.roc_auc(), 1.0);
        assert_eq!(perfect.best_point().unwrap().threshold, 0.8);
        // Inverted: revisits last. Points (P, R): (0, 0), (0, 0), (1/3, 1/2), (1/2, 1).
        let inverted = PrCurve::new(&[0.1, 0.2, 0.8, 0.9], &[true, true, false, false]);
        assert_eq!(inverted.roc_auc(), 0.0);
        let ap = 1.0 / 3.0 * 0.5 + 0.5 * 0.5;
        assert!((inverted.average_precision() - ap).abs() < 1e-12);
        assert!((inverted.max_f1() - 2.0 / 3.0).abs() < 1e-12);
    }

    #[test]
    fn empty_and_nan() {
        let empty = PrCurve::new(&[], &[]);
        assert_eq!(empty.max_f1(), 0.0);
        assert_eq!(empty.best_point(), None);
        // NaN ranks below every number.
        let curve = PrCurve::new(&[f64::NAN, 0.1], &[false, true]);
        assert_eq!(curve.points[0].threshold, 0.1);
        assert_eq!(curve.max_f1(), 1.0);
    }
}
