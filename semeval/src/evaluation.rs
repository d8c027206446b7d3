//! The evaluation of one detector on one set of labelled pairs, beside the chance level of
//! that set.

use crate::precision_recall::PrCurve;
use crate::{Error, Result};
use semgraph::pairs::LabelledPair;
use serde::{Deserialize, Serialize};

/// A labelled pair with a detector's score (higher: more alike).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ScoredPair {
    /// First frame.
    pub i: usize,
    /// Second frame.
    pub j: usize,
    /// Whether the pair is a revisit.
    pub positive: bool,
    /// The detector's score.
    pub score: f64,
}

impl ScoredPair {
    /// Pairs `pairs` with `scores`, in order.
    ///
    /// # Errors
    /// [`Error::ScoreCount`] when the lengths differ; `source` names the pairs.
    pub fn zip(source: &str, pairs: &[LabelledPair], scores: &[f64]) -> Result<Vec<ScoredPair>> {
        if pairs.len() != scores.len() {
            return Err(Error::ScoreCount {
                pairs: source.to_string(),
                scores: scores.len(),
                labels: pairs.len(),
            });
        }
        Ok(pairs
            .iter()
            .zip(scores)
            .map(|(p, &score)| ScoredPair {
                i: p.i,
                j: p.j,
                positive: p.positive,
                score,
            })
            .collect())
    }
}

/// The pairs of the second protocol, **revisits only**: revisits at least `min_frame_gap`
/// frames apart, every non-revisit kept. Pairs of a frame with itself or its neighbours are
/// revisits that any detector finds; this protocol counts the loop closures a user wants.
pub fn revisits_only(pairs: &[ScoredPair], min_frame_gap: usize) -> Vec<ScoredPair> {
    pairs
        .iter()
        .filter(|p| !p.positive || p.i.abs_diff(p.j) >= min_frame_gap)
        .copied()
        .collect()
}

/// Checks that a pair set can be evaluated: it has revisits and non-revisits.
///
/// # Errors
/// [`Error::EmptyPairs`] for no pairs, [`Error::OneClass`] when one class is missing; both
/// name `source`.
pub fn check_classes(source: &str, positives: usize, negatives: usize) -> Result<()> {
    if positives + negatives == 0 {
        return Err(Error::EmptyPairs {
            pairs: source.to_string(),
        });
    }
    if positives == 0 || negatives == 0 {
        return Err(Error::OneClass {
            pairs: source.to_string(),
            positives,
            negatives,
        });
    }
    Ok(())
}

/// What a detector that learned nothing scores on a pair set: a constant score puts every
/// pair above the threshold, so precision is the revisit share `p` and recall is 1.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Chance {
    /// Revisit share `p` of the pairs.
    pub positive_share: f64,
    /// Max F1 of a constant score, `2p / (1 + p)`.
    pub max_f1: f64,
    /// Average precision of a constant score, `p`.
    pub average_precision: f64,
}

impl Chance {
    /// The chance level of a set of `positives` revisits and `negatives` non-revisits
    /// (all zero for an empty set).
    ///
    /// ```
    /// let chance = semeval::Chance::of(1, 1);
    /// assert_eq!(chance.average_precision, 0.5);
    /// assert!((chance.max_f1 - 2.0 / 3.0).abs() < 1e-12);
    /// ```
    pub fn of(positives: usize, negatives: usize) -> Chance {
        let total = positives + negatives;
        let p = if total > 0 {
            positives as f64 / total as f64
        } else {
            0.0
        };
        Chance {
            positive_share: p,
            max_f1: if p > 0.0 { 2.0 * p / (1.0 + p) } else { 0.0 },
            average_precision: p,
        }
    }
}

/// How one detector did on a set of labelled pairs.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Evaluation {
    /// Revisit pairs.
    pub positives: usize,
    /// Non-revisit pairs.
    pub negatives: usize,
    /// Best F1 over all thresholds.
    pub max_f1: f64,
    /// The threshold of the best F1 (pairs scoring at least this are predicted revisits).
    pub threshold: f64,
    /// Precision at that threshold.
    pub precision: f64,
    /// Recall at that threshold.
    pub recall: f64,
    /// Average precision (step-wise area under the precision-recall curve).
    pub average_precision: f64,
    /// Area under the ROC curve (0.5 for a constant score).
    pub roc_auc: f64,
    /// The highest recall at precision 1 (0 when the top-scored pair is a non-revisit).
    #[serde(default)]
    pub recall_at_full_precision: f64,
    /// Extended precision, SSC's second metric: the mean of the precision at the lowest
    /// recall and the recall at precision 1 ([`PrCurve::extended_precision`]).
    #[serde(default, rename = "ep")]
    pub extended_precision: f64,
    /// The chance level of this pair set.
    pub chance: Chance,
}

impl Evaluation {
    /// Evaluates scored pairs; `source` names them in errors.
    ///
    /// ```
    /// use semeval::{Evaluation, ScoredPair};
    /// let pair = |positive, score| ScoredPair { i: 0, j: 1, positive, score };
    /// let e = Evaluation::new("demo", &[pair(true, 0.9), pair(false, 0.4), pair(false, 0.2)])?;
    /// assert_eq!((e.max_f1, e.threshold, e.roc_auc), (1.0, 0.9, 1.0));
    /// assert!((e.chance.max_f1 - 0.5).abs() < 1e-12); // p = 1/3
    /// # Ok::<(), semeval::Error>(())
    /// ```
    ///
    /// # Errors
    /// [`Error::EmptyPairs`] for no pairs, [`Error::OneClass`] when revisits or non-revisits
    /// are missing, [`Error::NonFiniteScore`] for a NaN or infinite score.
    pub fn new(source: &str, pairs: &[ScoredPair]) -> Result<Evaluation> {
        if let Some(p) = pairs.iter().find(|p| !p.score.is_finite()) {
            return Err(Error::NonFiniteScore {
                pairs: source.to_string(),
                i: p.i,
                j: p.j,
                score: p.score,
            });
        }
        let curve = Self::curve(pairs);
        check_classes(source, curve.positives, curve.negatives)?;
        let Some(best) = curve.best_point() else {
            return Err(Error::EmptyPairs {
                pairs: source.to_string(),
            });
        };
        Ok(Evaluation {
            positives: curve.positives,
            negatives: curve.negatives,
            max_f1: best.f1(),
            threshold: best.threshold,
            precision: best.precision,
            recall: best.recall,
            average_precision: curve.average_precision(),
            roc_auc: curve.roc_auc(),
            recall_at_full_precision: curve.recall_at_full_precision(),
            extended_precision: curve.extended_precision(),
            chance: Chance::of(curve.positives, curve.negatives),
        })
    }

    /// The precision-recall curve of scored pairs (for figures).
    pub fn curve(pairs: &[ScoredPair]) -> PrCurve {
        let scores: Vec<f64> = pairs.iter().map(|p| p.score).collect();
        let labels: Vec<bool> = pairs.iter().map(|p| p.positive).collect();
        PrCurve::new(&scores, &labels)
    }

    /// How far max F1 is above the chance level of the pair set.
    pub fn max_f1_over_chance(&self) -> f64 {
        self.max_f1 - self.chance.max_f1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scored(labels: &[bool], scores: &[f64]) -> Vec<ScoredPair> {
        labels
            .iter()
            .zip(scores)
            .enumerate()
            .map(|(k, (&positive, &score))| ScoredPair {
                i: k,
                j: k + 1,
                positive,
                score,
            })
            .collect()
    }

    #[test]
    fn a_constant_score_scores_exactly_the_chance_level() {
        // 3 revisits in 10 pairs: p = 0.3, chance max F1 = 0.6 / 1.3, chance AP = 0.3.
        let labels = [
            true, false, false, true, false, false, false, true, false, false,
        ];
        let e = Evaluation::new("c", &scored(&labels, &[0.42; 10])).unwrap();
        assert_eq!((e.positives, e.negatives), (3, 7));
        assert!((e.chance.max_f1 - 0.6 / 1.3).abs() < 1e-12);
        assert!((e.max_f1 - e.chance.max_f1).abs() < 1e-12);
        assert!((e.average_precision - 0.3).abs() < 1e-12);
        assert_eq!(e.roc_auc, 0.5);
        assert!(e.max_f1_over_chance().abs() < 1e-12);
    }

    #[test]
    fn best_operating_point_is_reported() {
        // Threshold 0.5 gives TP 2, FP 1 of 2 revisits: P 2/3, R 1, F1 0.8; threshold 0.9
        // gives P 1, R 1/2, F1 2/3.
        let e = Evaluation::new(
            "b",
            &scored(&[true, false, true, false], &[0.9, 0.7, 0.5, 0.1]),
        )
        .unwrap();
        assert_eq!(e.threshold, 0.5);
        assert!((e.precision - 2.0 / 3.0).abs() < 1e-12);
        assert_eq!(e.recall, 1.0);
        assert!((e.max_f1 - 0.8).abs() < 1e-12);
        // AUC: 0.9 beats both negatives, 0.5 beats one: 3 / 4.
        assert_eq!(e.roc_auc, 0.75);
    }

    #[test]
    fn bad_pair_sets_are_typed_errors() {
        assert!(matches!(
            Evaluation::new("x.txt", &[]),
            Err(Error::EmptyPairs { .. })
        ));
        let one_class = Evaluation::new("x.txt", &scored(&[true, true], &[0.1, 0.2]));
        assert!(
            matches!(
                one_class,
                Err(Error::OneClass {
                    positives: 2,
                    negatives: 0,
                    ..
                })
            ),
            "{one_class:?}"
        );
        let nan = Evaluation::new("x.txt", &scored(&[true, false], &[f64::NAN, 0.2]));
        assert!(matches!(nan, Err(Error::NonFiniteScore { i: 0, .. })));
        let err = ScoredPair::zip("x.txt", &[], &[0.5]).unwrap_err();
        assert_eq!(err.to_string(), "x.txt: 1 scores for 0 pairs");
    }

    #[test]
    fn revisits_only_drops_near_revisits_and_keeps_negatives() {
        let pairs = [
            ScoredPair {
                i: 5,
                j: 5,
                positive: true,
                score: 1.0,
            },
            ScoredPair {
                i: 10,
                j: 150,
                positive: true,
                score: 0.6,
            },
            ScoredPair {
                i: 3,
                j: 4,
                positive: false,
                score: 0.2,
            },
            ScoredPair {
                i: 140,
                j: 41,
                positive: true,
                score: 0.3,
            },
        ];
        let kept: Vec<(usize, usize)> = revisits_only(&pairs, 100)
            .iter()
            .map(|p| (p.i, p.j))
            .collect();
        assert_eq!(kept, [(10, 150), (3, 4)]);
    }
}
