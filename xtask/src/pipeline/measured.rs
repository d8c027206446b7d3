//! The measurements the tables are made of: every method's scores on every test sequence,
//! read from `OUT/scores/` and `OUT/scores-ssc/`, evaluated under the pair protocols.

use super::scores::{PairList, scores_path};
use semeval::{
    Chance, Error as EvalError, Evaluation, PrCurve, ScoredPair, read_scores, revisits_only,
};
use std::collections::BTreeMap;
use std::path::Path;

/// Frames two scans must be apart for a revisit to count in the revisits-only protocol.
pub const REVISIT_GAP_FRAMES: usize = 100;

/// The pair protocols.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Protocol {
    /// Every listed pair (SG_PR's lists: each frame with itself and its neighbours too).
    Standard,
    /// Revisits at least [`REVISIT_GAP_FRAMES`] apart, the same non-revisits.
    RevisitsOnly,
    /// SSC's pairs: revisits more than 50 frames apart, 100 non-revisits each.
    Ssc,
}

impl Protocol {
    /// Every pair protocol.
    pub const ALL: [Protocol; 3] = [Protocol::Standard, Protocol::RevisitsOnly, Protocol::Ssc];

    /// The list whose scores it evaluates.
    pub fn list(self) -> PairList {
        match self {
            Protocol::Standard | Protocol::RevisitsOnly => PairList::Published,
            Protocol::Ssc => PairList::Ssc,
        }
    }
}

/// The scored pairs of one method on one sequence, under one protocol.
#[derive(Clone, Debug, PartialEq)]
pub struct Measurement {
    /// The pairs.
    pub pairs: Vec<ScoredPair>,
    /// Their evaluation (`None`: the protocol leaves one class empty).
    pub evaluation: Option<Evaluation>,
}

/// Every measurement of a run, by (method, sequence, protocol).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Measured {
    /// The measurements.
    pub cells: BTreeMap<(String, String, Protocol), Measurement>,
    /// The test sequences, in order.
    pub sequences: Vec<String>,
}

impl Measured {
    /// Reads the scores of `methods` on `sequences` from `OUT/scores/`; a method without a
    /// file for a sequence is left out.
    ///
    /// # Errors
    /// The reader's errors naming the file.
    pub fn load(out: &Path, methods: &[String], sequences: &[String]) -> anyhow::Result<Measured> {
        let mut measured = Measured {
            sequences: sequences.to_vec(),
            ..Measured::default()
        };
        for method in methods {
            for sequence in sequences {
                for protocol in Protocol::ALL {
                    let path = scores_path(out, protocol.list(), method, sequence);
                    if !path.is_file() {
                        continue;
                    }
                    let pairs = read_scores(&path)?;
                    let pairs = match protocol {
                        Protocol::RevisitsOnly => revisits_only(&pairs, REVISIT_GAP_FRAMES),
                        Protocol::Standard | Protocol::Ssc => pairs,
                    };
                    // A set without both classes (revisits only, on a short drive) has no
                    // max F1; any other failure (a NaN score) is the file's fault.
                    let source = path.display().to_string();
                    let evaluation = match Evaluation::new(&source, &pairs) {
                        Ok(evaluation) => Some(evaluation),
                        Err(EvalError::EmptyPairs { .. } | EvalError::OneClass { .. }) => None,
                        Err(e) => return Err(e.into()),
                    };
                    measured.cells.insert(
                        (method.clone(), sequence.clone(), protocol),
                        Measurement { pairs, evaluation },
                    );
                }
            }
        }
        Ok(measured)
    }

    /// The evaluation of `method` on `sequence` under `protocol`.
    pub fn evaluation(
        &self,
        method: &str,
        sequence: &str,
        protocol: Protocol,
    ) -> Option<&Evaluation> {
        self.cells
            .get(&(method.to_string(), sequence.to_string(), protocol))?
            .evaluation
            .as_ref()
    }

    /// Max F1 of `method` on `sequence` under `protocol`.
    pub fn max_f1(&self, method: &str, sequence: &str, protocol: Protocol) -> Option<f64> {
        Some(self.evaluation(method, sequence, protocol)?.max_f1)
    }

    /// The mean max F1 of `method` over the test sequences (`None` unless every sequence
    /// has one).
    pub fn mean_max_f1(&self, method: &str, protocol: Protocol) -> Option<f64> {
        self.mean(method, protocol, |e| e.max_f1)
    }

    /// The mean of `metric` of `method`'s evaluations over the test sequences (`None`
    /// unless every sequence has one).
    pub fn mean(
        &self,
        method: &str,
        protocol: Protocol,
        metric: impl Fn(&Evaluation) -> f64,
    ) -> Option<f64> {
        let values: Option<Vec<f64>> = self
            .sequences
            .iter()
            .map(|s| Some(metric(self.evaluation(method, s, protocol)?)))
            .collect();
        values
            .filter(|v| !v.is_empty())
            .map(|v| v.iter().sum::<f64>() / v.len() as f64)
    }

    /// The chance level of `sequence`'s pairs under `protocol` (the same pairs for every
    /// method: read from the first method measured there).
    pub fn chance(&self, sequence: &str, protocol: Protocol) -> Option<Chance> {
        self.cells
            .iter()
            .find(|((_, s, p), _)| s == sequence && *p == protocol)
            .and_then(|(_, m)| m.evaluation.as_ref())
            .map(|e| e.chance)
    }

    /// The precision-recall curve of `method` on `sequence`.
    pub fn curve(&self, method: &str, sequence: &str, protocol: Protocol) -> Option<PrCurve> {
        let m = self
            .cells
            .get(&(method.to_string(), sequence.to_string(), protocol))?;
        Some(Evaluation::curve(&m.pairs))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write_scores_file(out: &Path, text: &str) {
        let path = scores_path(out, PairList::Published, "ours", "08");
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(path, text).unwrap();
    }

    #[test]
    fn a_nan_score_is_an_error_naming_the_file_not_a_missing_cell() {
        let dir = tempfile::tempdir().unwrap();
        write_scores_file(
            dir.path(),
            "frame_i,frame_j,label,score\n0,200,1,0.9\n0,300,0,NaN\n",
        );
        let Err(error) = Measured::load(dir.path(), &["ours".into()], &["08".into()]) else {
            panic!("a NaN score must fail");
        };
        let message = error.to_string();
        assert!(message.contains("08.csv"), "{message}");
        assert!(message.contains("NaN"), "{message}");
    }

    #[test]
    fn a_set_without_revisits_far_apart_has_no_revisits_only_cell() {
        let dir = tempfile::tempdir().unwrap();
        // Both revisits are neighbours (under 100 frames apart): the revisits-only set
        // keeps the two non-revisits only.
        write_scores_file(
            dir.path(),
            "frame_i,frame_j,label,score\n0,1,1,0.9\n5,6,1,0.8\n0,300,0,0.2\n5,400,0,0.7\n",
        );
        let measured = Measured::load(dir.path(), &["ours".into()], &["08".into()]).unwrap();
        assert_eq!(measured.max_f1("ours", "08", Protocol::Standard), Some(1.0));
        assert_eq!(measured.max_f1("ours", "08", Protocol::RevisitsOnly), None);
    }
}
