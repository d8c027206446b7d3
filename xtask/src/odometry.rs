//! `cargo xtask odometry`: scan-to-map odometry of a sequence, KITTI-format poses in the
//! dataset's camera frame, and the ATE when the sequence has ground truth.

use crate::progress::bar;
use crate::registration_args::RegistrationArgs;
use anyhow::bail;
use semgraph::write_folder_atomic;
use semreg::run_odometry;
use serde_json::json;
use std::path::{Path, PathBuf};
use xtask::pipeline::slam_output::write_json;
use xtask::pipeline::write_trajectory;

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

/// Runs the command. The pose file and its metrics are written together, or not at all.
pub fn run(args: Args) -> anyhow::Result<()> {
    let Some(name) = args.out.file_name().and_then(|n| n.to_str()) else {
        bail!("--out {}: not a file name", args.out.display());
    };
    let reg = &args.registration;
    let input = reg.input(!reg.no_semantics)?;
    let frames = input.scans.frames().to_vec();
    let progress = bar(frames.len(), &format!("odometry {}", reg.sequence));
    let run = run_odometry(
        input.scans.as_ref(),
        reg.odometry_config()?,
        reg.policy()?,
        &mut |done| progress.set_position(done as u64),
    )?;
    progress.finish_and_clear();
    let poses = input.truth.to_camera_frame(&run.poses);
    let ate = input.truth.ate(&poses)?;
    let hz = run.scans_per_second();
    let low_confidence = run.low_confidence.len();
    let variant = if reg.no_semantics {
        "geometric"
    } else {
        "semantic"
    };
    let metrics = json!({
        "sequence": reg.sequence,
        "simulated": reg.simulate,
        "variant": variant,
        "deskew": !reg.no_deskew,
        "frames": frames.len(),
        "first_frame": frames[0],
        "scans_per_second": hz,
        "low_confidence_frames": low_confidence,
        "ate": ate,
    });
    let folder = args.out.parent().filter(|p| !p.as_os_str().is_empty());
    write_folder_atomic(folder.unwrap_or(Path::new(".")), |staging| {
        write_trajectory(&staging.join(name), &poses)?;
        write_json(&staging.join(format!("{name}.json")), &metrics)
    })?;
    println!(
        "{variant} odometry of {} frames: {hz:.1} scans/s (one thread), {low_confidence} low-confidence, ATE {} -> {}",
        frames.len(),
        ate.map_or("n/a".into(), |a| format!("{:.3} m", a.rmse)),
        args.out.display()
    );
    Ok(())
}
