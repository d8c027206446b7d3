//! Who queries what: the stored frames of each query, and the best candidates a detector
//! finds among them.

use crate::{Error, Result};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// The retrieval protocol's settings.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RetrievalProtocol {
    /// Query `i` searches the frames `j <= i - min_frame_gap`, in the sequence's own frame
    /// numbers (a run on every 5th frame searches frames at least 10 scans back).
    pub min_frame_gap: usize,
    /// A candidate within this protocol distance of the query (metres, the camera-frame
    /// x-z plane) is a true detection; a query with a stored frame this close is a revisit
    /// query.
    pub radius: f64,
    /// Candidates kept per query, best first (recall@k is measured up to this `k`).
    pub top_k: usize,
}

impl Default for RetrievalProtocol {
    /// A 50-frame gap, 3 m, the best 5 candidates kept.
    fn default() -> Self {
        RetrievalProtocol {
            min_frame_gap: 50,
            radius: 3.0,
            top_k: 5,
        }
    }
}

/// One candidate of a query.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Candidate {
    /// The stored frame.
    pub frame: usize,
    /// The detector's score of (query, frame): higher is more alike.
    pub score: f64,
}

/// A query's best candidates, best first.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Retrieved {
    /// The query frame.
    pub query: usize,
    /// At most [`RetrievalProtocol::top_k`] candidates, by decreasing score (equal scores:
    /// the earlier frame first).
    pub candidates: Vec<Candidate>,
}

impl RetrievalProtocol {
    /// The same protocol with another radius (e.g. the 5 m of SSC's recall figures).
    pub fn with_radius(self, radius: f64) -> RetrievalProtocol {
        RetrievalProtocol { radius, ..self }
    }

    /// The frames `query` searches: those of `frames` (ascending) at most
    /// `query - min_frame_gap`.
    pub fn stored<'a>(&self, frames: &'a [usize], query: usize) -> &'a [usize] {
        let Some(last) = query.checked_sub(self.min_frame_gap) else {
            return &[];
        };
        &frames[..frames.partition_point(|&f| f <= last)]
    }

    /// Runs a detector over a sequence of `frames` (ascending, each once): every frame
    /// with stored frames queries them, `score(query, stored)` giving one score per stored
    /// frame, and keeps its best [`RetrievalProtocol::top_k`]. Queries run in parallel;
    /// the result is in query order. `source` names the sequence in errors.
    ///
    /// # Errors
    /// [`Error::ScoreCount`] when `score` returns another number of scores than frames,
    /// [`Error::NonFiniteScore`] for a NaN or infinite score, [`Error::Config`] when
    /// `frames` is not ascending or `top_k` is 0; `score`'s own errors.
    pub fn retrieve<F>(&self, source: &str, frames: &[usize], score: F) -> Result<Vec<Retrieved>>
    where
        F: Fn(usize, &[usize]) -> Result<Vec<f64>> + Sync,
    {
        if self.top_k == 0 {
            return Err(Error::Config(
                "a retrieval keeps at least 1 candidate".into(),
            ));
        }
        if frames.windows(2).any(|w| w[0] >= w[1]) {
            return Err(Error::Config(format!(
                "{source}: the frames of a retrieval run must be ascending, each once"
            )));
        }
        frames
            .par_iter()
            .filter(|&&query| !self.stored(frames, query).is_empty())
            .map(|&query| {
                let stored = self.stored(frames, query);
                let scores = score(query, stored)?;
                if scores.len() != stored.len() {
                    return Err(Error::ScoreCount {
                        pairs: format!("{source}, query {query}"),
                        scores: scores.len(),
                        labels: stored.len(),
                    });
                }
                if let Some((k, &s)) = scores.iter().enumerate().find(|(_, s)| !s.is_finite()) {
                    return Err(Error::NonFiniteScore {
                        pairs: source.to_string(),
                        i: query,
                        j: stored[k],
                        score: s,
                    });
                }
                Ok(Retrieved {
                    query,
                    candidates: best(stored, &scores, self.top_k),
                })
            })
            .collect()
    }
}

/// The `k` best of `frames` by `scores` (finite), best first; equal scores: earlier frame.
fn best(frames: &[usize], scores: &[f64], k: usize) -> Vec<Candidate> {
    let mut ranked: Vec<Candidate> = frames
        .iter()
        .zip(scores)
        .map(|(&frame, &score)| Candidate { frame, score })
        .collect();
    let order =
        |a: &Candidate, b: &Candidate| b.score.total_cmp(&a.score).then(a.frame.cmp(&b.frame));
    if ranked.len() > k {
        ranked.select_nth_unstable_by(k - 1, order);
        ranked.truncate(k);
    }
    ranked.sort_by(order);
    ranked
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_query_searches_the_frames_at_least_the_gap_back() {
        let protocol = RetrievalProtocol::default();
        let frames: Vec<usize> = (0..300).step_by(5).collect();
        assert!(protocol.stored(&frames, 45).is_empty());
        assert_eq!(protocol.stored(&frames, 50), [0]);
        assert_eq!(protocol.stored(&frames, 64), [0, 5, 10]);
        assert_eq!(protocol.stored(&frames, 65).len(), 4);
    }

    #[test]
    fn the_best_candidates_come_first_and_ties_go_to_the_earlier_frame() {
        let protocol = RetrievalProtocol {
            min_frame_gap: 2,
            top_k: 2,
            ..Default::default()
        };
        let frames = [0, 1, 2, 3, 4];
        // Query q scores stored frame j as 1 / (1 + |q - 2j|); query 4 scores all alike.
        let retrieved = protocol
            .retrieve("line", &frames, |q, stored| {
                Ok(stored
                    .iter()
                    .map(|&j| {
                        if q == 4 {
                            0.5
                        } else {
                            1.0 / (1.0 + (q as f64 - 2.0 * j as f64).abs())
                        }
                    })
                    .collect())
            })
            .unwrap();
        let queries: Vec<usize> = retrieved.iter().map(|r| r.query).collect();
        assert_eq!(queries, [2, 3, 4]);
        let top = |q: usize| -> Vec<usize> {
            retrieved[q - 2]
                .candidates
                .iter()
                .map(|c| c.frame)
                .collect()
        };
        assert_eq!(top(2), [0]);
        assert_eq!(top(3), [1, 0]);
        assert_eq!(top(4), [0, 1]); // all tied: the earliest frames
        let err = protocol
            .retrieve("line", &frames, |_, _| Ok(vec![f64::NAN]))
            .unwrap_err();
        assert!(
            matches!(err, Error::NonFiniteScore { i: 2, j: 0, .. }),
            "{err}"
        );
        let err = protocol
            .retrieve("line", &frames, |_, _| Ok(vec![]))
            .unwrap_err();
        assert!(matches!(err, Error::ScoreCount { .. }), "{err}");
        assert!(
            protocol
                .retrieve("line", &[3, 1], |_, s| Ok(vec![0.0; s.len()]))
                .is_err()
        );
    }
}
