//! `cargo xtask pairs`: labelled evaluation pairs of a sequence.

use crate::sequence_args::SequenceArgs;
use anyhow::Context;
use semgraph::dataset::SequenceDir;
use semgraph::pairs::{PairCounts, PairGeneration, PairSet, PairThresholds, write_labelled_pairs};
use std::path::{Path, PathBuf};

/// Flags of `cargo xtask pairs`.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    input: SequenceArgs,
    /// A published pair list (`i j` a line) to label; without it a list is generated.
    #[arg(long)]
    list: Option<PathBuf>,
    /// Output file (`i j label distance` a line); counts go to `FILE.counts.json`.
    #[arg(long)]
    out: PathBuf,
    /// Seed of a generated list.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    #[command(flatten)]
    generation: GenerationArgs,
}

/// The protocols a generated list follows.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Protocol {
    /// As SG_PR's lists: every revisit (each frame with itself included), and
    /// `--negatives-per-positive` non-revisits each, pairs `--min-frame-gap` apart or more.
    SgPr,
    /// SSC's (`lilin-hitcrt/SSC`): revisits more than 50 frames apart, 100 non-revisits
    /// each (as `--min-frame-gap 51 --negatives-per-positive 100`).
    Ssc,
    /// True revisits, more than 50 frames apart, and as many non-revisits: what VSG's
    /// network trains on (as `--min-frame-gap 51`).
    Revisits,
}

/// How a pair list is generated when none is given.
#[derive(clap::Args, Clone, Copy)]
pub struct GenerationArgs {
    /// The protocol of a generated list.
    #[arg(long, value_enum, default_value = "sg-pr")]
    protocol: Protocol,
    /// Negatives per positive in a generated list.
    #[arg(long, default_value_t = 1.0, conflicts_with = "protocol", value_parser = crate::flag_values::positive_f64)]
    negatives_per_positive: f64,
    /// In a generated list, leave out revisits of frames fewer than this apart (0: keep
    /// all, as SG_PR's lists, which pair each frame with itself); non-revisits are drawn at
    /// any gap.
    #[arg(long, default_value_t = 0, conflicts_with = "protocol")]
    min_frame_gap: usize,
}

impl GenerationArgs {
    /// The generation settings, drawing with `seed`.
    fn generation(self, seed: u64) -> PairGeneration {
        match self.protocol {
            Protocol::Ssc => PairGeneration::ssc(seed),
            Protocol::Revisits => PairGeneration::revisits(seed),
            Protocol::SgPr => PairGeneration {
                thresholds: PairThresholds::default(),
                negatives_per_positive: self.negatives_per_positive,
                seed,
                min_frame_gap: self.min_frame_gap,
            },
        }
    }
}

/// The labelled pairs of `sequence`: the published `list` labelled by the sequence's poses,
/// or, without a list, pairs generated over the frames that have a scan (drawn with `seed`).
/// Returns the pairs, their counts and a name of where they came from.
///
/// # Errors
/// A missing or malformed poses file or list, a list naming a frame without a pose, a
/// sequence without scans.
pub fn sequence_pairs(
    sequence: &SequenceDir,
    list: Option<&Path>,
    (generation, seed): (GenerationArgs, u64),
) -> anyhow::Result<(PairSet, PairCounts, String)> {
    let poses = sequence.camera_poses()?;
    // A published list needs no scans.
    let frames = match list {
        Some(_) => Vec::new(),
        None => sequence.frames()?,
    };
    let source = match list {
        Some(list) => list.display().to_string(),
        None => format!("pairs generated over {}", sequence.root.display()),
    };
    let generation = generation.generation(seed);
    let (set, counts) =
        semgraph::pairs::sequence_pairs(list, &poses, &frames, &generation, &source)?;
    Ok((set, counts, source))
}

/// Runs the command.
pub fn run(args: Args) -> anyhow::Result<()> {
    let (set, counts, _) = sequence_pairs(
        &args.input.dir(),
        args.list.as_deref(),
        (args.generation, args.seed),
    )?;
    write_labelled_pairs(&args.out, &set, &counts)
        .with_context(|| format!("writing {}", args.out.display()))?;
    println!(
        "{} positives, {} negatives, {} ambiguous left out -> {}",
        counts.positives,
        counts.negatives,
        counts.ambiguous,
        args.out.display()
    );
    Ok(())
}
