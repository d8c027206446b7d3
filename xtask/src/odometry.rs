//! `cargo xtask odometry`: scan-to-map odometry of a sequence, KITTI-format poses in the
//! dataset's camera frame, and the ATE when the sequence has ground truth.

use crate::progress::bar;
use crate::registration_args::RegistrationArgs;
use crate::trajectory_io::write_trajectory;
use anyhow::Context;
use semreg::Odometry;
use serde_json::json;
use std::path::PathBuf;
use std::time::Instant;

/// Flags of `cargo xtask odometry`.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    registration: RegistrationArgs,
    /// Output pose file (KITTI format, one line per processed frame); metrics go to
    /// `FILE.json`.
    #[arg(long)]
    out: PathBuf,
}

/// Runs the command.
pub fn run(args: Args) -> anyhow::Result<()> {
    let reg = &args.registration;
    let input = reg.input(!reg.no_semantics)?;
    let frames = input.scans.frames().to_vec();
    let mut odometry = Odometry::new(reg.odometry_config()?, reg.policy()?);
    let progress = bar(frames.len(), &format!("odometry {}", reg.sequence));
    let mut busy = std::time::Duration::ZERO;
    let mut low_confidence = 0;
    for &frame in &frames {
        let scan = input
            .scans
            .scan(frame)
            .with_context(|| format!("frame {frame}"))?;
        let start = Instant::now();
        let step = odometry.step(&scan);
        busy += start.elapsed();
        low_confidence += usize::from(step.low_confidence.is_some());
        progress.inc(1);
    }
    progress.finish_and_clear();
    let poses = input.truth.to_camera_frame(odometry.poses());
    write_trajectory(&args.out, &poses)?;
    let ate = input.truth.ate(&poses)?;
    let hz = frames.len() as f64 / busy.as_secs_f64().max(1e-9);
    let variant = if reg.no_semantics {
        "geometric"
    } else {
        "semantic"
    };
    println!(
        "{variant} odometry of {} frames: {hz:.1} scans/s (one thread), {low_confidence} low-confidence, ATE {} -> {}",
        frames.len(),
        ate.map_or("n/a".into(), |a| format!("{:.3} m", a.rmse)),
        args.out.display()
    );
    let metrics = json!({
        "sequence": reg.sequence,
        "simulated": reg.simulate,
        "variant": variant,
        "frames": frames.len(),
        "first_frame": frames[0],
        "scans_per_second": hz,
        "low_confidence_frames": low_confidence,
        "ate": ate,
    });
    let path = PathBuf::from(format!("{}.json", args.out.display()));
    semgraph::write_atomic(&path, serde_json::to_string_pretty(&metrics)?.as_bytes())
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}
