//! Simulates a short VLP-16 sequence along the generated trajectory "00" and writes it in the
//! SemanticKITTI layout, then reads one scan back with `semgraph`.
//!
//! `cargo run -p semsim --example vlp16_sequence [OUT]` (default: a temporary folder).

use semgraph::dataset::SequenceDir;
use semsim::{LidarConfig, SequenceOptions, Trajectory, simulate_sequence};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let temporary = tempfile::tempdir()?;
    let out = std::env::args()
        .nth(1)
        .map_or_else(|| temporary.path().to_path_buf(), Into::into);

    // The built-in street-grid drive; `Trajectory::load` reads KITTI's ground truth instead.
    let trajectory = Trajectory::generated("00");
    let options = SequenceOptions {
        lidar: LidarConfig::vlp16(),
        frames: Some(0..50),
        stride: 10,
        ..SequenceOptions::new(&out, "00")
    };
    let report = simulate_sequence(&trajectory, &options, &|_frame| {})?;
    println!(
        "{} scans written ({} points) to {}",
        report.written,
        report.points,
        out.join("sequences/00").display()
    );

    // The folder is a SemanticKITTI sequence: the same readers as for the real dataset.
    let scan = SequenceDir::new(&out, "00").read_frame(10)?;
    println!(
        "frame 10: {} points, {} labelled as road",
        scan.scan.len(),
        scan.labels.iter().filter(|l| l.semantic() == 40).count()
    );
    Ok(())
}
