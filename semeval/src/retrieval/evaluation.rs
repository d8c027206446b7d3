//! How a detector did under the retrieval protocol, beside a random candidate.

use super::protocol::{RetrievalProtocol, Retrieved};
use crate::precision_recall::PrCurve;
use crate::{Error, Result};
use semgraph::math::Iso3;
use semgraph::pairs::protocol_distance;
use serde::{Deserialize, Serialize};

/// What a detector that picks a random stored frame for each query, at a constant score,
/// gets in expectation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RetrievalChance {
    /// Precision of predicting every query a revisit: `E[TP] / queries`.
    pub precision: f64,
    /// F1 of predicting every query a revisit: with `E[TP]` the expected true detections
    /// (`m / n` a revisit query, `m` of its `n` stored frames within the radius), precision
    /// `E[TP] / queries` and recall `E[TP] / revisit queries`.
    pub max_f1: f64,
    /// `recall_at_k[k - 1]`: the mean over revisit queries of the chance that `k` random
    /// stored frames hold one within the radius, `1 - C(n - m, k) / C(n, k)`.
    pub recall_at_k: Vec<f64>,
}

/// The metrics of one detector on one sequence under [`RetrievalProtocol`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RetrievalEvaluation {
    /// The protocol.
    pub protocol: RetrievalProtocol,
    /// Queries (frames with at least one stored frame).
    pub queries: usize,
    /// Queries with a stored frame within the radius.
    pub revisit_queries: usize,
    /// The best F1 of thresholding the top candidates' scores: a query scoring at least
    /// the threshold is a detection, true when its top candidate is within the radius;
    /// recall is over the revisit queries.
    pub max_f1: f64,
    /// The threshold of the best F1.
    pub threshold: f64,
    /// Precision at that threshold.
    pub precision: f64,
    /// Recall at that threshold.
    pub recall: f64,
    /// The highest recall with no false detection.
    pub recall_at_full_precision: f64,
    /// Extended precision of the same curve ([`PrCurve::extended_precision`]).
    #[serde(rename = "ep")]
    pub extended_precision: f64,
    /// `recall_at_k[k - 1]`: revisit queries with a candidate within the radius among
    /// their best `k`, over the revisit queries, for `k` up to the protocol's `top_k`.
    pub recall_at_k: Vec<f64>,
    /// A random candidate's expectation.
    pub chance: RetrievalChance,
}

/// What evaluating a retrieval run counts, query by query.
struct Tally {
    /// The top candidate's score of every query.
    top_scores: Vec<f64>,
    /// Whether each query's top candidate is within the radius.
    top_correct: Vec<bool>,
    /// Queries with a stored frame within the radius.
    revisit_queries: usize,
    /// Expected true detections of a random candidate.
    expected_tp: f64,
    /// `hits_at_k[k - 1]`: revisit queries with a near frame among their best `k`.
    hits_at_k: Vec<usize>,
    /// `chance_at_k[k - 1]`: the sum over revisit queries of a random hit among `k`.
    chance_at_k: Vec<f64>,
}

impl Tally {
    /// Counts (see [`RetrievalEvaluation::new`] for the arguments and errors).
    fn new(
        source: &str,
        retrieved: &[Retrieved],
        frames: &[usize],
        poses: &[Iso3],
        protocol: &RetrievalProtocol,
    ) -> Result<Tally> {
        let pose = |query: usize, frame: usize| {
            poses.get(frame).ok_or_else(|| Error::MissingFrame {
                pairs: source.to_string(),
                i: query,
                j: frame,
                frame,
                missing: format!("it has no pose ({} poses)", poses.len()),
            })
        };
        let within = |q: usize, f: usize| -> Result<bool> {
            Ok(protocol_distance(pose(q, q)?, pose(q, f)?) <= protocol.radius)
        };
        let k_max = protocol.top_k;
        let mut tally = Tally {
            top_scores: Vec::with_capacity(retrieved.len()),
            top_correct: Vec::with_capacity(retrieved.len()),
            revisit_queries: 0,
            expected_tp: 0.0,
            hits_at_k: vec![0; k_max],
            chance_at_k: vec![0.0; k_max],
        };
        for r in retrieved {
            let stored = protocol.stored(frames, r.query);
            if stored.is_empty() || frames.binary_search(&r.query).is_err() {
                return Err(Error::Config(format!(
                    "{source}: frame {} is not a query of these frames",
                    r.query
                )));
            }
            let Some(top) = r.candidates.first() else {
                return Err(Error::Config(format!(
                    "{source}: query {} has no candidate",
                    r.query
                )));
            };
            if let Some(c) = r.candidates.iter().find(|c| !c.score.is_finite()) {
                return Err(Error::NonFiniteScore {
                    pairs: source.to_string(),
                    i: r.query,
                    j: c.frame,
                    score: c.score,
                });
            }
            tally.top_scores.push(top.score);
            tally.top_correct.push(within(r.query, top.frame)?);
            let mut near = 0usize;
            for &f in stored {
                near += usize::from(within(r.query, f)?);
            }
            if near == 0 {
                continue;
            }
            tally.revisit_queries += 1;
            let n = stored.len();
            tally.expected_tp += near as f64 / n as f64;
            let mut first_hit = None;
            for (rank, c) in r.candidates.iter().take(k_max).enumerate() {
                if within(r.query, c.frame)? {
                    first_hit = Some(rank);
                    break;
                }
            }
            for k in 1..=k_max {
                tally.hits_at_k[k - 1] += usize::from(first_hit.is_some_and(|rank| rank < k));
                tally.chance_at_k[k - 1] += 1.0 - all_far_chance(n, near, k);
            }
        }
        Ok(tally)
    }

    /// The precision-recall curve of the top candidates.
    fn curve(&self) -> PrCurve {
        PrCurve::with_positives(&self.top_scores, &self.top_correct, self.revisit_queries)
    }
}

impl RetrievalEvaluation {
    /// Evaluates the `retrieved` candidates of a sequence whose scored frames are `frames`
    /// (ascending), under camera-frame `poses` indexed by frame; `source` names the run in
    /// errors.
    ///
    /// # Errors
    /// [`Error::MissingFrame`] for a frame without a pose; [`Error::Config`] for a query
    /// without candidates, or one that is not a query of `frames` under the protocol;
    /// [`Error::OneClass`] when no query is a revisit query (recall is undefined);
    /// [`Error::NonFiniteScore`] for a NaN or infinite score.
    pub fn new(
        source: &str,
        retrieved: &[Retrieved],
        frames: &[usize],
        poses: &[Iso3],
        protocol: &RetrievalProtocol,
    ) -> Result<RetrievalEvaluation> {
        let tally = Tally::new(source, retrieved, frames, poses, protocol)?;
        let revisit_queries = tally.revisit_queries;
        if revisit_queries == 0 {
            return Err(Error::OneClass {
                pairs: source.to_string(),
                positives: 0,
                negatives: retrieved.len(),
            });
        }
        let curve = tally.curve();
        let best = curve.best_point().unwrap_or(crate::PrPoint {
            threshold: f64::INFINITY,
            true_positives: 0,
            false_positives: 0,
            precision: 0.0,
            recall: 0.0,
        });
        let queries = retrieved.len();
        let share = |count: f64| count / revisit_queries as f64;
        Ok(RetrievalEvaluation {
            protocol: *protocol,
            queries,
            revisit_queries,
            max_f1: best.f1(),
            threshold: best.threshold,
            precision: best.precision,
            recall: best.recall,
            recall_at_full_precision: curve.recall_at_full_precision(),
            extended_precision: curve.extended_precision(),
            recall_at_k: tally.hits_at_k.iter().map(|&h| share(h as f64)).collect(),
            chance: RetrievalChance {
                precision: tally.expected_tp / queries as f64,
                // F1 of precision E / Q and recall E / Qr: 2E / (Q + Qr).
                max_f1: 2.0 * tally.expected_tp / (queries + revisit_queries) as f64,
                recall_at_k: tally.chance_at_k.iter().map(|&c| share(c)).collect(),
            },
        })
    }

    /// The precision-recall curve of the top candidates (for figures): arguments and
    /// errors as [`RetrievalEvaluation::new`].
    ///
    /// # Errors
    /// As [`RetrievalEvaluation::new`], but for no revisit query.
    pub fn curve(
        source: &str,
        retrieved: &[Retrieved],
        frames: &[usize],
        poses: &[Iso3],
        protocol: &RetrievalProtocol,
    ) -> Result<PrCurve> {
        Ok(Tally::new(source, retrieved, frames, poses, protocol)?.curve())
    }

    /// Recall@k (0 beyond the protocol's `top_k`).
    pub fn recall_at(&self, k: usize) -> f64 {
        k.checked_sub(1)
            .and_then(|i| self.recall_at_k.get(i))
            .copied()
            .unwrap_or(0.0)
    }
}

/// The chance that `k` distinct frames drawn at random from `n`, `near` of them within the
/// radius, are all far: `C(n - near, k) / C(n, k)` (1 when `k` is 0).
fn all_far_chance(n: usize, near: usize, k: usize) -> f64 {
    let k = k.min(n);
    (0..k)
        .map(|t| (n - near).saturating_sub(t) as f64 / (n - t) as f64)
        .product()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::retrieval::Candidate;

    /// Eight frames on a line (x in metres): 4 revisits 0 at 0.5 m, 5 revisits 1, 7
    /// revisits 2; 3 and 6 see new places. A gap of 3 frames.
    fn hand_made() -> (Vec<usize>, Vec<Iso3>, RetrievalProtocol) {
        let x = [0.0, 10.0, 20.0, 30.0, 0.5, 10.5, 40.0, 20.2];
        let poses = x.iter().map(|&x| Iso3::translation(x, 0.0, 0.0)).collect();
        let protocol = RetrievalProtocol {
            min_frame_gap: 3,
            ..Default::default()
        };
        ((0..8).collect(), poses, protocol)
    }

    fn query(query: usize, candidates: &[(usize, f64)]) -> Retrieved {
        Retrieved {
            query,
            candidates: candidates
                .iter()
                .map(|&(frame, score)| Candidate { frame, score })
                .collect(),
        }
    }

    /// The metrics worked out by hand. Queries 3 to 7 (stored: frames up to q - 3);
    /// revisit queries 4, 5, 7. Top candidates by score: 4 -> 0 (0.9, right), 5 -> 2 (0.8,
    /// wrong; 1 is second), 6 -> 3 (0.6, wrong), 7 -> 2 (0.5, right), 3 -> 0 (0.2, wrong).
    ///
    /// | threshold | TP | FP | precision | recall | F1 |
    /// | 0.9 | 1 | 0 | 1 | 1/3 | 1/2 |
    /// | 0.8 | 1 | 1 | 1/2 | 1/3 | 2/5 |
    /// | 0.6 | 1 | 2 | 1/3 | 1/3 | 1/3 |
    /// | 0.5 | 2 | 2 | 1/2 | 2/3 | 4/7 |
    /// | 0.2 | 2 | 3 | 2/5 | 2/3 | 1/2 |
    ///
    /// Max F1 4/7 at 0.5; recall at precision 1: 1/3; EP (1 + 1/3) / 2; recall@1 2/3,
    /// recall@2 and on 1. Chance: stored frames n = 1, 2, 3, 4, 5 for queries 3 to 7, one
    /// near for 4, 5, 7: E[TP] = 1/2 + 1/3 + 1/5 = 31/30; F1 2E / (5 + 3) = 31/120;
    /// recall@1 E / 3 = 31/90; recall@2: query 4 (n 2) surely, query 5 (n 3) 1 - 1/3,
    /// query 7 (n 5) 1 - (4/5)(3/4) = 2/5: (1 + 2/3 + 2/5) / 3 = 31/45.
    #[test]
    fn a_hand_made_sequence_has_its_closed_form_metrics() {
        let (frames, poses, protocol) = hand_made();
        let retrieved = [
            query(3, &[(0, 0.2)]),
            query(4, &[(0, 0.9), (1, 0.1)]),
            query(5, &[(2, 0.8), (1, 0.7), (0, 0.1)]),
            query(6, &[(3, 0.6), (0, 0.5), (1, 0.4), (2, 0.3)]),
            query(7, &[(2, 0.5), (4, 0.4), (0, 0.3), (1, 0.2), (3, 0.1)]),
        ];
        let e = RetrievalEvaluation::new("line", &retrieved, &frames, &poses, &protocol).unwrap();
        let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
        assert_eq!((e.queries, e.revisit_queries), (5, 3));
        assert!(close(e.max_f1, 4.0 / 7.0), "{e:?}");
        assert_eq!(e.threshold, 0.5);
        assert!(close(e.recall_at_full_precision, 1.0 / 3.0));
        assert!(close(e.extended_precision, 2.0 / 3.0));
        assert!(close(e.recall_at(1), 2.0 / 3.0));
        assert_eq!(e.recall_at(2), 1.0);
        assert_eq!(e.recall_at(5), 1.0);
        assert!(close(e.chance.max_f1, 31.0 / 120.0), "{:?}", e.chance);
        assert!(close(e.chance.recall_at_k[0], 31.0 / 90.0));
        assert!(close(e.chance.recall_at_k[1], 31.0 / 45.0));
        assert!(close(e.chance.recall_at_k[4], 1.0));

        // At 30 m every query is a revisit query.
        let wide = RetrievalEvaluation::new(
            "line",
            &retrieved,
            &frames,
            &poses,
            &protocol.with_radius(30.0),
        )
        .unwrap();
        assert_eq!(wide.revisit_queries, 5);
        // A query that is not one (frame 2 has no stored frame 3 back).
        let err =
            RetrievalEvaluation::new("line", &[query(2, &[(0, 1.0)])], &frames, &poses, &protocol)
                .unwrap_err();
        assert!(err.to_string().contains("not a query"), "{err}");
        let none = RetrievalEvaluation::new("line", &retrieved[..1], &frames, &poses, &protocol);
        assert!(matches!(none, Err(Error::OneClass { .. })), "{none:?}");
    }

    #[test]
    fn the_chance_of_drawing_only_far_frames_is_hypergeometric() {
        // n = 10 stored frames, 3 near: P(a hit among 4 draws) = 1 - C(7,4)/C(10,4) = 1 - 35/210.
        assert!((1.0 - all_far_chance(10, 3, 4) - (1.0 - 35.0 / 210.0)).abs() < 1e-12);
        assert_eq!(all_far_chance(2, 1, 5), 0.0);
        assert_eq!(all_far_chance(4, 0, 2), 1.0);
    }
}
