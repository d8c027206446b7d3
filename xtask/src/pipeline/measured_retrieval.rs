//! The retrieval runs the tables are made of: every method's candidates on every test
//! sequence, read from `OUT/retrieval/`, evaluated with true detections within 3 m and
//! within 5 m.

use super::evaluate::LOOSE_RADIUS_M;
use super::scores::retrieval_path;
use semeval::PrCurve;
use semeval::retrieval::{RetrievalEvaluation, RetrievalProtocol, read_retrieved};
use semgraph::math::Iso3;
use std::collections::BTreeMap;
use std::path::Path;

/// One test sequence of a retrieval run: its scored frames and its camera-frame poses.
pub struct RetrievalSequence<'a> {
    /// The sequence name.
    pub name: &'a str,
    /// The frames that queried and were stored, ascending.
    pub frames: &'a [usize],
    /// Poses indexed by frame.
    pub poses: Vec<Iso3>,
}

/// One method's retrieval run on one sequence.
#[derive(Clone, Debug, PartialEq)]
pub struct RetrievalCell {
    /// Within 3 m.
    pub strict: RetrievalEvaluation,
    /// Within 5 m.
    pub loose: RetrievalEvaluation,
    /// The precision-recall curve of the top candidates, within 3 m.
    pub curve: PrCurve,
}

/// Every retrieval run of a reproduction, by (method, sequence).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RetrievalMeasured {
    /// The runs.
    pub cells: BTreeMap<(String, String), RetrievalCell>,
    /// The test sequences, in order.
    pub sequences: Vec<String>,
}

impl RetrievalMeasured {
    /// Reads the retrieval runs of `methods` on `sequences`; a method without a file for
    /// a sequence, or a sequence without a revisit query, is left out.
    ///
    /// # Errors
    /// The reader's errors naming the file; a file whose queries do not fit the frames.
    pub fn load(
        out: &Path,
        methods: &[String],
        sequences: &[RetrievalSequence<'_>],
    ) -> anyhow::Result<RetrievalMeasured> {
        let mut measured = RetrievalMeasured {
            sequences: sequences.iter().map(|s| s.name.to_string()).collect(),
            ..RetrievalMeasured::default()
        };
        let protocol = RetrievalProtocol::default();
        for method in methods {
            for s in sequences {
                let path = retrieval_path(out, method, s.name);
                if !path.is_file() {
                    continue;
                }
                let retrieved = read_retrieved(&path)?;
                let source = path.display().to_string();
                let evaluate = |p: &RetrievalProtocol| {
                    RetrievalEvaluation::new(&source, &retrieved, s.frames, &s.poses, p)
                };
                let strict = match evaluate(&protocol) {
                    Ok(e) => e,
                    Err(semeval::Error::OneClass { .. }) => continue,
                    Err(e) => return Err(e.into()),
                };
                let cell = RetrievalCell {
                    loose: evaluate(&protocol.with_radius(LOOSE_RADIUS_M))?,
                    curve: RetrievalEvaluation::curve(
                        &source, &retrieved, s.frames, &s.poses, &protocol,
                    )?,
                    strict,
                };
                measured
                    .cells
                    .insert((method.clone(), s.name.to_string()), cell);
            }
        }
        Ok(measured)
    }

    /// The run of `method` on `sequence`.
    pub fn get(&self, method: &str, sequence: &str) -> Option<&RetrievalCell> {
        self.cells.get(&(method.to_string(), sequence.to_string()))
    }

    /// The mean of `metric` of `method`'s runs over the test sequences (`None` unless every
    /// sequence has one).
    pub fn mean(&self, method: &str, metric: impl Fn(&RetrievalCell) -> f64) -> Option<f64> {
        let values: Option<Vec<f64>> = self
            .sequences
            .iter()
            .map(|s| Some(metric(self.get(method, s)?)))
            .collect();
        values
            .filter(|v| !v.is_empty())
            .map(|v| v.iter().sum::<f64>() / v.len() as f64)
    }

    /// A run on `sequence` (the chance level is the same for every method's).
    pub fn any(&self, sequence: &str) -> Option<&RetrievalCell> {
        self.cells
            .iter()
            .find(|((_, s), _)| s == sequence)
            .map(|(_, c)| c)
    }
}
