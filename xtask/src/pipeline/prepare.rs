//! Stage 1 of a reproduction run: simulate a sequence, build its graphs and generate its
//! revisit pairs (over the simulated frames only). Scans and graphs already written are kept.

use super::Progress;
use super::reproduce::ReproduceConfig;
use anyhow::bail;
use semgraph::GraphConfig;
use semgraph::SemanticGraph;
use semgraph::batch::{build_sequence_graphs, graph_path};
use semgraph::dataset::SequenceDir;
use semgraph::graph_file::read_graph;
use semgraph::pairs::{PairGeneration, PairSet, generate_pairs, write_labelled_pairs};
use semsim::{SequenceOptions, Trajectory, simulate_sequence};
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Frames (at 10 Hz) two scans must be apart to form a pair: revisits, not neighbours.
const REVISIT_GAP_FRAMES: usize = 100;

/// A sequence ready for the protocol: its graphs by frame and its labelled pairs.
pub struct PreparedSequence {
    /// Graphs by frame.
    pub graphs: BTreeMap<usize, SemanticGraph>,
    /// Labelled pairs (also written to `OUT/pairs/NN.txt`).
    pub pairs: PairSet,
}

/// Simulates sequence `name` into `dataset`, builds its graphs into `OUT/graphs` and writes
/// its pairs to `OUT/pairs/NN.txt`.
///
/// # Errors
/// Simulation, graph and pair errors naming their file; a sequence with no revisit or no
/// non-revisit pair.
pub fn prepare_sequence(
    config: &ReproduceConfig,
    dataset: &Path,
    name: &str,
    progress: Progress,
) -> anyhow::Result<PreparedSequence> {
    let trajectory = Trajectory::load(&config.trajectory, name)?;
    let mut options = SequenceOptions::new(dataset, name);
    options.stride = config.stride;
    options.frames = config.frames.clone();
    options.lidar = config.lidar.clone();
    options.world.seed = config.seed;
    options.jobs = config.jobs;
    let frames = options.frame_list(trajectory.len());
    let done = AtomicUsize::new(0);
    let tick = |stage: &str| {
        let n = done.fetch_add(1, Ordering::Relaxed) + 1;
        progress(&format!("{stage} {name}"), n, frames.len());
    };
    simulate_sequence(&trajectory, &options, &|_| tick("simulate"))?;
    done.store(0, Ordering::Relaxed);

    let dir = SequenceDir::new(dataset, name);
    let graph_dir = config.out.join("graphs");
    build_sequence_graphs(
        &dir,
        name,
        &graph_dir,
        &GraphConfig::default(),
        config.jobs,
        &|_| tick("graphs"),
    )?;
    let mut graphs = BTreeMap::new();
    for &frame in &frames {
        graphs.insert(frame, read_graph(&graph_path(&graph_dir, name, frame))?);
    }

    let poses: Vec<_> = frames.iter().map(|&f| trajectory.camera_poses[f]).collect();
    // Only true revisits count: frames less than 10 s (100 frames) apart are left out.
    let min_frame_gap = REVISIT_GAP_FRAMES.div_ceil(config.stride.max(1));
    let generation = PairGeneration {
        seed: config.seed,
        min_frame_gap,
        ..PairGeneration::default()
    };
    let mut pairs = generate_pairs(&poses, &generation);
    for p in &mut pairs.pairs {
        (p.i, p.j) = (frames[p.i], frames[p.j]);
    }
    let counts = pairs.counts(generation.thresholds, Some(config.seed));
    write_labelled_pairs(
        &config.out.join("pairs").join(format!("{name}.txt")),
        &pairs,
        &counts,
    )?;
    if pairs.positives() == 0 || pairs.negatives() == 0 {
        bail!(
            "sequence {name}: {} positives and {} negatives: too few frames",
            pairs.positives(),
            pairs.negatives()
        );
    }
    Ok(PreparedSequence { graphs, pairs })
}
