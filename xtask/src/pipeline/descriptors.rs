//! Scan Context and Intensity Scan Context on a test sequence's scans, as they are and
//! under the robustness perturbations, scored on the same pairs as the networks. Runs while
//! the scans are on disk; the scores go to `OUT/scores/{sc,isc}[-rotation|-occlusion]/`.

use super::Progress;
use super::config::ReproduceConfig;
use super::graph_sets::GraphSet;
use super::scores::{method_id, scores_or};
use semeval::{
    DescribeOptions, ScanContextConfig, ScoredPair, describe_pair_frames, score_descriptor_pairs,
};
use semgraph::dataset::SequenceDir;
use semgraph::pairs::LabelledPair;

/// A descriptor's settings.
type DescriptorConfig = fn() -> ScanContextConfig;

/// The descriptors, by method name.
pub const DESCRIPTORS: [(&str, DescriptorConfig); 2] = [
    ("sc", ScanContextConfig::scan_context),
    ("isc", ScanContextConfig::intensity),
];

/// The graph sets whose perturbations the descriptors are also scored under.
pub const DESCRIPTOR_SETS: [GraphSet; 3] =
    [GraphSet::Clean, GraphSet::Rotation, GraphSet::Occlusion];

/// Scores every descriptor under every perturbation on `pairs` of sequence `name` (files
/// already there are kept); `source` names the pairs in errors.
///
/// # Errors
/// A pair naming a frame without a scan; the reader's and writer's errors naming the file.
pub fn score_descriptors(
    config: &ReproduceConfig,
    dir: &SequenceDir,
    name: &str,
    source: &str,
    pairs: &[LabelledPair],
    progress: Progress,
) -> anyhow::Result<()> {
    for (base, descriptor) in DESCRIPTORS {
        for set in DESCRIPTOR_SETS {
            let method = method_id(base, set);
            scores_or(&config.out, &method, name, || {
                let options = DescribeOptions {
                    config: descriptor(),
                    perturbation: set.perturbation(),
                    seed: config.seed,
                    jobs: config.jobs,
                };
                let stage = format!("{method} {name}");
                let descriptors =
                    describe_pair_frames(dir, source, pairs, &options, &|done, total| {
                        progress(&stage, done, total)
                    })?;
                let scores = score_descriptor_pairs(source, &descriptors, pairs)?;
                Ok(ScoredPair::zip(source, pairs, &scores)?)
            })?;
        }
    }
    Ok(())
}
