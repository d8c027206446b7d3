//! `cargo xtask slam`: odometry, loop closure with the paper's network and pose-graph
//! optimisation of a sequence; trajectories, loops, the g2o graph and the ATE of both.

use crate::device_arg::DeviceArg;
use crate::flag_values::{at_least_one, unit_interval};
use crate::progress::bar;
use crate::registration_args::RegistrationArgs;
use anyhow::Context;
use clap::ValueEnum;
use semeval::ScanContextConfig;
use semgat::FusedBackend;
use semgat::{BackendJob, Device, ModelKind};
use semgraph::write_folder_atomic;
use semreg::{LoopScorer, SlamConfig, run_slam};
use serde_json::json;
use std::path::{Path, PathBuf};
use xtask::pipeline::slam_output::{write_json, write_slam_result};
use xtask::pipeline::trajectories::FALSE_LOOP_M;
use xtask::pipeline::{
    DescriptorScorer, GraphScorer, VSG_SCORE_THRESHOLD, VsgScorer, vsg_loop_search, vsg_slam_config,
};

/// What scores loop candidates.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum Scorer {
    /// The paper's model (SemanticLoopClosure).
    Slc,
    /// The SGPR baseline.
    Sgpr,
    /// Intensity Scan Context (the paper's ISC-based comparison), no network.
    Isc,
    /// Scan Context, no network.
    Sc,
    /// VSG, the true-loop detector: candidates anywhere on the map ranked by the
    /// landmark-distance signature, the best verified by graph matching, with the network
    /// of `--checkpoint` (a record of the paper's model, e.g. a run's
    /// `models/vsg-network/model.mpk`).
    Vsg,
}

/// Flags of `cargo xtask slam`.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    registration: RegistrationArgs,
    /// Output folder: `odometry.txt`, `optimized.txt`, `loops.json`, `graph.g2o`,
    /// `metrics.json`.
    #[arg(long)]
    out: PathBuf,
    /// Checkpoint of a network scorer: a released `.pth` or the project's own record
    /// (default: the released model of `--scorer` in the shared folder).
    #[arg(long)]
    checkpoint: Option<PathBuf>,
    /// What scores the candidates: a network (whose checkpoint `--checkpoint` holds) or a
    /// scan descriptor.
    #[arg(long, value_enum, default_value = "slc")]
    scorer: Scorer,
    /// Every n-th frame is a keyframe (graph node, encoded, queried).
    #[arg(long, default_value_t = 1, value_parser = at_least_one)]
    keyframe_every: usize,
    /// Each of the top candidates must score at least this, 0 to 1 (default: 0.999 for a
    /// network's probability, 0.5 for a descriptor's similarity, 0.33 for VSG).
    #[arg(long, value_parser = unit_interval)]
    score_threshold: Option<f32>,
    /// Seed of candidate and node sampling.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Where a network scorer runs.
    #[command(flatten)]
    device: DeviceArg,
}

/// Runs the command. The folder's files are written together, or none of them.
pub fn run(args: Args) -> anyhow::Result<()> {
    let reg = &args.registration;
    // The scorer builds semantic graphs: labels are needed even with --no-semantics.
    let input = reg.input(true)?;
    let frames = input.scans.frames().to_vec();
    let truth = &input.truth;
    let device = args.device.checked()?;
    let mut scorer = loop_scorer(args.scorer, args.checkpoint.as_deref(), args.seed, device)?;
    let mut config = SlamConfig {
        odometry: reg.odometry_config()?,
        keyframe_every: args.keyframe_every,
        ..SlamConfig::default()
    };
    if let Some(threshold) = args.score_threshold {
        config.loops.score_threshold = threshold;
    } else if matches!(args.scorer, Scorer::Isc | Scorer::Sc) {
        config.loops.score_threshold = DescriptorScorer::SCORE_THRESHOLD;
    } else if args.scorer == Scorer::Vsg {
        config.loops.score_threshold = VSG_SCORE_THRESHOLD;
    }
    if args.scorer == Scorer::Vsg {
        vsg_loop_search(&mut config.loops);
    }
    config.loops.seed = args.seed;
    let threshold = config.loops.score_threshold;
    let progress = bar(frames.len(), &format!("slam {}", reg.sequence));
    let run = run_slam(
        input.scans.as_ref(),
        config,
        reg.policy()?,
        scorer.as_mut(),
        &mut |done| progress.set_position(done as u64),
    )?;
    progress.finish_and_clear();
    let hz = run.scans_per_second();
    let result = run.result;

    let ate = write_folder_atomic(&args.out, |dir| {
        let ate = write_slam_result(dir, &result, truth)?;
        let metrics = json!({
        "sequence": reg.sequence,
        "simulated": reg.simulate,
        "scorer": args.scorer.to_possible_value().map(|v| v.get_name().to_owned()),
        "variant": if reg.no_semantics { "geometric" } else { "semantic" },
        "deskew": !reg.no_deskew,
        "frames": frames.len(),
        "keyframes": result.keyframe_frames.len(),
        "loops": result.loops.len(),
        "false_loops": ate.false_loops(FALSE_LOOP_M),
        "seconds": run.busy.as_secs_f64(),
        "scans_per_second": hz,
        "low_confidence_frames": result.low_confidence.len(),
        "score_threshold": threshold,
        "ate_odometry": ate.odometry,
        "ate_optimized": ate.optimized,
        "optimization": result.report,
        });
        write_json(&dir.join("metrics.json"), &metrics)?;
        anyhow::Ok(ate)
    })?;
    let (ate_odometry, ate_optimized) = (ate.odometry, ate.optimized);
    let fmt = |a: &Option<semeval::ate::AteReport>| {
        a.map_or("n/a".into(), |a| format!("{:.3} m", a.rmse))
    };
    println!(
        "slam {}: {} frames, {} loops, {:.1} scans/s; ATE odometry {} -> optimized {} -> {}",
        reg.sequence,
        frames.len(),
        result.loops.len(),
        hz,
        fmt(&ate_odometry),
        fmt(&ate_optimized),
        args.out.display()
    );
    Ok(())
}

/// The loop scorer of `choice`; a network loads `checkpoint` (default: its released one)
/// on `device`.
fn loop_scorer(
    choice: Scorer,
    checkpoint: Option<&Path>,
    seed: u64,
    device: Device,
) -> anyhow::Result<Box<dyn LoopScorer>> {
    // The paper's model or SGPR: `checkpoint`, else the released one in the shared folder.
    let graph_network = |kind: ModelKind, released: &str| {
        let checkpoint = checkpoint.map_or_else(
            || {
                semgraph::shared::shared_dir()
                    .join("reference/checkpoints")
                    .join(released)
            },
            Path::to_path_buf,
        );
        Network::Graph(kind, checkpoint)
    };
    let network = match choice {
        Scorer::Isc => {
            return Ok(Box::new(DescriptorScorer::new(
                ScanContextConfig::intensity(),
            )));
        }
        Scorer::Sc => {
            return Ok(Box::new(DescriptorScorer::new(
                ScanContextConfig::scan_context(),
            )));
        }
        Scorer::Vsg => {
            let Some(checkpoint) = checkpoint else {
                anyhow::bail!("--scorer vsg needs --checkpoint: a record of its network");
            };
            Network::Vsg(checkpoint.to_path_buf())
        }
        Scorer::Slc => graph_network(ModelKind::Slc, "slc_fusion_best.pth"),
        Scorer::Sgpr => graph_network(ModelKind::Sgpr, "sgpr_model.pth"),
    };
    let path = network.checkpoint().to_path_buf();
    device
        .run(LoadScorer { network, seed })
        .context("--device")?
        .with_context(|| format!("loading {}", path.display()))
}

/// A network scorer to load: the paper's or SGPR's from a checkpoint, or VSG's network.
enum Network {
    Graph(ModelKind, PathBuf),
    Vsg(PathBuf),
}

impl Network {
    fn checkpoint(&self) -> &Path {
        match self {
            Network::Graph(_, path) | Network::Vsg(path) => path,
        }
    }
}

/// Loads a network scorer on the device's backend.
struct LoadScorer {
    network: Network,
    seed: u64,
}

impl BackendJob for LoadScorer {
    type Output = anyhow::Result<Box<dyn LoopScorer>>;

    fn run<B: FusedBackend>(self, _device: &B::Device) -> Self::Output {
        Ok(match self.network {
            Network::Graph(kind, checkpoint) => {
                Box::new(GraphScorer::<B>::load(kind, &checkpoint, self.seed)?)
            }
            Network::Vsg(checkpoint) => {
                let stem = checkpoint.with_extension("");
                Box::new(VsgScorer::<B>::load(&stem, vsg_slam_config(), self.seed)?)
            }
        })
    }
}
