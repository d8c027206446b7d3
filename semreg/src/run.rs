//! Whole runs over a [`ScanSource`]: odometry alone, or the loop-closing SLAM, with the time
//! they took. The entry points for commands and pipelines.

use crate::loop_closure::LoopScorer;
use crate::math::Iso3;
use crate::odometry::{Odometry, OdometryConfig};
use crate::semantics::ClassPolicy;
use crate::slam::{Slam, SlamConfig, SlamResult};
use crate::source::ScanSource;
use crate::{Error, Result};
use semgraph::LabelledScan;
use std::borrow::Borrow;
use std::time::{Duration, Instant};

/// What [`run_odometry`] estimated.
#[derive(Clone, Debug)]
pub struct OdometryRun {
    /// The frames processed, in order.
    pub frames: Vec<usize>,
    /// The LiDAR pose of each frame in the frame of the first scan.
    pub poses: Vec<Iso3>,
    /// Frames whose pose is a low-confidence estimate, with the reason.
    pub low_confidence: Vec<(usize, String)>,
    /// Time spent in odometry (reading or producing the scans excluded), on one thread.
    pub busy: Duration,
}

/// What [`run_slam`] estimated.
#[derive(Debug)]
pub struct SlamRun {
    /// Odometry, loops, the optimised trajectory and the pose graph.
    pub result: SlamResult,
    /// Time spent in odometry, loop detection and optimisation (reading or producing the
    /// scans excluded).
    pub busy: Duration,
}

impl OdometryRun {
    /// Scans per second of [`OdometryRun::busy`].
    pub fn scans_per_second(&self) -> f64 {
        rate(self.frames.len(), self.busy)
    }
}

impl SlamRun {
    /// Scans per second of [`SlamRun::busy`].
    pub fn scans_per_second(&self) -> f64 {
        rate(self.result.frames.len(), self.busy)
    }
}

fn rate(scans: usize, busy: Duration) -> f64 {
    scans as f64 / busy.as_secs_f64().max(1e-9)
}

/// Feeds `scans` (frame numbers and scans, in order) to `process`, timing `process` only;
/// `progress(done)` after each. `process`'s errors are tagged with the frame.
fn for_each_scan<S: Borrow<LabelledScan>>(
    scans: impl IntoIterator<Item = Result<(usize, S)>>,
    progress: &mut dyn FnMut(usize),
    mut process: impl FnMut(usize, &LabelledScan) -> Result<()>,
) -> Result<Duration> {
    let mut busy = Duration::ZERO;
    for (done, scan) in scans.into_iter().enumerate() {
        let (frame, scan) = scan?;
        let start = Instant::now();
        process(frame, scan.borrow()).map_err(|e| at_frame(frame, e))?;
        busy += start.elapsed();
        progress(done + 1);
    }
    Ok(busy)
}

/// Every scan of `source` in order, a read error tagged with its frame.
fn scans_of(source: &dyn ScanSource) -> impl Iterator<Item = Result<(usize, LabelledScan)>> + '_ {
    source.frames().iter().map(|&frame| {
        let scan = source.scan(frame).map_err(|e| at_frame(frame, e))?;
        Ok((frame, scan))
    })
}

/// `error`, saying at which frame it happened.
fn at_frame(frame: usize, error: Error) -> Error {
    Error::Frame {
        frame,
        source: Box::new(error),
    }
}

/// Scan-to-map odometry over every scan of `source`.
///
/// # Errors
/// Whatever the source fails with when a scan cannot be read or produced.
pub fn run_odometry(
    source: &dyn ScanSource,
    config: OdometryConfig,
    policy: ClassPolicy,
    progress: &mut dyn FnMut(usize),
) -> Result<OdometryRun> {
    let mut odometry = Odometry::new(config, policy);
    let mut low_confidence = Vec::new();
    let busy = for_each_scan(scans_of(source), progress, |frame, scan| {
        if let Some(reason) = odometry.step(scan).low_confidence {
            low_confidence.push((frame, reason));
        }
        Ok(())
    })?;
    Ok(OdometryRun {
        frames: source.frames().to_vec(),
        poses: odometry.poses().to_vec(),
        low_confidence,
        busy,
    })
}

/// Odometry, loop detection with `scorer`, verification and pose-graph optimisation over
/// every scan of `source`.
///
/// # Errors
/// Source and scorer errors, [`Error::Numerical`] when the pose graph cannot be solved.
pub fn run_slam(
    source: &dyn ScanSource,
    config: SlamConfig,
    policy: ClassPolicy,
    scorer: &mut dyn LoopScorer,
    progress: &mut dyn FnMut(usize),
) -> Result<SlamRun> {
    run_slam_on(scans_of(source), config, policy, scorer, progress)
}

/// [`run_slam`] over `scans` as they come (frame numbers and scans, in order; a scan may be
/// shared, e.g. an `Arc` that other systems are driven with too); an error item ends the
/// run with that error.
///
/// # Errors
/// As [`run_slam`].
pub fn run_slam_on<S: Borrow<LabelledScan>>(
    scans: impl IntoIterator<Item = Result<(usize, S)>>,
    config: SlamConfig,
    policy: ClassPolicy,
    scorer: &mut dyn LoopScorer,
    progress: &mut dyn FnMut(usize),
) -> Result<SlamRun> {
    let mut slam = Slam::new(config, policy, scorer);
    let mut busy = for_each_scan(scans, progress, |frame, scan| {
        slam.add_scan(frame, scan).map(|_| ())
    })?;
    let start = Instant::now();
    let result = slam.finish()?;
    busy += start.elapsed();
    Ok(SlamRun { result, busy })
}
