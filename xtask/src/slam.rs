//! `cargo xtask slam`: odometry, loop closure with the paper's network and pose-graph
//! optimisation of a sequence; trajectories, loops, the g2o graph and the ATE of both.

use crate::progress::bar;
use crate::registration_args::RegistrationArgs;
use anyhow::Context;
use clap::ValueEnum;
use semeval::ScanContextConfig;
use semgat::ModelKind;
use semreg::math::Iso3;
use semreg::{LoopScorer, SlamConfig, run_slam};
use serde_json::json;
use std::path::{Path, PathBuf};
use xtask::pipeline::{DescriptorScorer, GraphScorer, write_trajectory};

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
    #[arg(long, default_value_t = 1)]
    keyframe_every: usize,
    /// Each of the top candidates must score at least this (default: 0.999 for a
    /// network's probability, 0.5 for a descriptor's similarity).
    #[arg(long)]
    score_threshold: Option<f32>,
    /// Seed of candidate and node sampling.
    #[arg(long, default_value_t = 0)]
    seed: u64,
}

/// Runs the command.
pub fn run(args: Args) -> anyhow::Result<()> {
    let reg = &args.registration;
    // The scorer builds semantic graphs: labels are needed even with --no-semantics.
    let input = reg.input(true)?;
    let frames = input.scans.frames().to_vec();
    let truth = &input.truth;
    let mut scorer = loop_scorer(args.scorer, args.checkpoint.as_deref(), args.seed)?;
    let mut config = SlamConfig {
        odometry: reg.odometry_config()?,
        keyframe_every: args.keyframe_every.max(1),
        ..SlamConfig::default()
    };
    config.loops.score_threshold = args.score_threshold.unwrap_or(match args.scorer {
        Scorer::Slc | Scorer::Sgpr => 0.999,
        Scorer::Isc | Scorer::Sc => 0.5,
    });
    config.loops.seed = args.seed;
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

    let odometry = truth.to_camera_frame(&result.odometry);
    let optimized = truth.to_camera_frame(&result.optimized);
    write_trajectory(&args.out.join("odometry.txt"), &odometry)?;
    write_trajectory(&args.out.join("optimized.txt"), &optimized)?;
    semreg::g2o::write_g2o(&args.out.join("graph.g2o"), &result.graph)?;
    let loops_json: Vec<_> = result
        .loops
        .iter()
        .enumerate()
        .map(|(k, l)| {
            json!({
                "query": l.query_frame,
                "match": l.match_frame,
                "score": l.score,
                "fitness": l.fitness,
                "relative_pose": pose_json(&l.relative),
                "final_weight": result.loop_weights.get(k),
            })
        })
        .collect();
    write_json(
        &args.out.join("loops.json"),
        &json!({ "loops": loops_json }),
    )?;
    let (ate_odometry, ate_optimized) = (truth.ate(&odometry)?, truth.ate(&optimized)?);
    let metrics = json!({
        "sequence": reg.sequence,
        "simulated": reg.simulate,
        "scorer": args.scorer.to_possible_value().map(|v| v.get_name().to_owned()),
        "variant": if reg.no_semantics { "geometric" } else { "semantic" },
        "deskew": !reg.no_deskew,
        "frames": frames.len(),
        "keyframes": result.keyframe_frames.len(),
        "loops": result.loops.len(),
        "seconds": run.busy.as_secs_f64(),
        "scans_per_second": hz,
        "low_confidence_frames": result.low_confidence.len(),
        "ate_odometry": ate_odometry,
        "ate_optimized": ate_optimized,
        "optimization": result.report,
    });
    write_json(&args.out.join("metrics.json"), &metrics)?;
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

/// The loop scorer of `choice`; a network loads `checkpoint` (default: its released one).
fn loop_scorer(
    choice: Scorer,
    checkpoint: Option<&Path>,
    seed: u64,
) -> anyhow::Result<Box<dyn LoopScorer>> {
    let (kind, released) = match choice {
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
        Scorer::Slc => (ModelKind::Slc, "slc_fusion_best.pth"),
        Scorer::Sgpr => (ModelKind::Sgpr, "sgpr_model.pth"),
    };
    let checkpoint = checkpoint.map_or_else(
        || {
            semgraph::shared::shared_dir()
                .join("reference/checkpoints")
                .join(released)
        },
        Path::to_path_buf,
    );
    let scorer = GraphScorer::<semgat::CpuBackend>::load(kind, &checkpoint, seed)
        .with_context(|| format!("loading {}", checkpoint.display()))?;
    Ok(Box::new(scorer))
}

/// A pose as `{"translation": [x, y, z], "quaternion": [x, y, z, w]}`.
fn pose_json(pose: &Iso3) -> serde_json::Value {
    let t = pose.translation.vector;
    let q = pose.rotation.quaternion();
    json!({ "translation": [t.x, t.y, t.z], "quaternion": [q.i, q.j, q.k, q.w] })
}

fn write_json(path: &Path, value: &serde_json::Value) -> anyhow::Result<()> {
    semgraph::write_atomic(path, serde_json::to_string_pretty(value)?.as_bytes())
        .with_context(|| format!("writing {}", path.display()))
}
