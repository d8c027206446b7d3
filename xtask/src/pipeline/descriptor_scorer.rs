//! A Scan Context or Intensity Scan Context loop scorer for the SLAM run: each keyframe's
//! descriptor built once from its scan, candidates scored by the column-shift similarity
//! (the ISC-based detection the paper compares its loop closure with).

use super::keyframes::{Keyframes, scorer_error};
use semeval::{ScanContext, ScanContextConfig};
use semgraph::LabelledScan;
use semreg::LoopScorer;

/// A [`LoopScorer`] on a scan descriptor: the similarity `1 - d` of the best column shift.
pub struct DescriptorScorer {
    config: ScanContextConfig,
    descriptors: Keyframes<ScanContext>,
}

impl DescriptorScorer {
    /// The similarity each of the top candidates must reach by default (chosen here:
    /// ISC-LOAM's own test is on another similarity).
    pub const SCORE_THRESHOLD: f32 = 0.5;

    /// A scorer on descriptors of `config` (e.g. [`ScanContextConfig::intensity`]).
    pub fn new(config: ScanContextConfig) -> DescriptorScorer {
        DescriptorScorer {
            config,
            descriptors: Keyframes::new(),
        }
    }
}

impl LoopScorer for DescriptorScorer {
    fn add_keyframe(&mut self, keyframe: usize, scan: &LabelledScan) -> semreg::Result<()> {
        self.descriptors.add(keyframe, || {
            ScanContext::new(&scan.scan.xyz, &scan.scan.remission, &self.config)
                .map_err(scorer_error)
        })
    }

    fn score(&mut self, query: usize, candidates: &[usize]) -> semreg::Result<Vec<f32>> {
        let q = self.descriptors.get(query)?;
        candidates
            .iter()
            .map(|&c| {
                let similarity = q
                    .similarity(self.descriptors.get(c)?)
                    .map_err(scorer_error)?;
                #[allow(clippy::cast_possible_truncation)] // a similarity in [0, 1]
                Ok(similarity as f32)
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use semgraph::Scan;

    /// A ring of points at `radius` whose remission rises with the azimuth, rotated by
    /// `shift` sectors of 6 degrees.
    fn ring_scan(radius: f32, shift: usize) -> LabelledScan {
        let mut scan = Scan::default();
        for k in 0..360 {
            let azimuth = ((k + 6 * shift) as f32).to_radians();
            scan.xyz
                .push([radius * azimuth.cos(), radius * azimuth.sin(), 0.5]);
            scan.remission.push(k as f32 / 360.0);
        }
        LabelledScan {
            labels: vec![Default::default(); scan.xyz.len()],
            scan,
            dropped_non_finite: 0,
        }
    }

    #[test]
    fn a_rotated_scan_scores_above_another_place() {
        let mut scorer = DescriptorScorer::new(ScanContextConfig::intensity());
        scorer.add_keyframe(0, &ring_scan(10.0, 0)).unwrap();
        scorer.add_keyframe(1, &ring_scan(10.0, 7)).unwrap();
        scorer.add_keyframe(2, &ring_scan(50.0, 0)).unwrap();
        let scores = scorer.score(0, &[1, 2]).unwrap();
        assert!((scores[0] - 1.0).abs() < 1e-6, "{scores:?}");
        assert!(scores[1] < 0.5, "{scores:?}");
        assert!(scorer.score(0, &[3]).is_err());
        assert!(scorer.add_keyframe(5, &ring_scan(1.0, 0)).is_err());
    }
}
