//! A simulated drive written in the KITTI-360 layout (see [`semgraph::kitti360`]): raw scans
//! without labels, IMU and camera-0 poses, the calibration, and the annotated windows
//! (static and dynamic `.ply` files) from which a scan's labels are recovered.
//!
//! KITTI-360 annotates accumulated points, not scans. Here a static window holds the
//! points of scans taken at rest along its frames (every frame by default, one point per
//! voxel and label), so the annotation is a map of the world free of motion distortion; a
//! dynamic window holds the moving objects' points of each frame's raw scan, stamped with
//! the frame. Classes are mapped from the simulator's SemanticKITTI ids to
//! KITTI-360's by [`kitti360_class`].

use crate::classes::class;
use crate::frames::FrameSimulator;
use crate::sequence::{Provenance, SequenceOptions};
use crate::trajectory::Trajectory;
use crate::{Error, Result};
use nalgebra::{Matrix3, Point3, Rotation3, Translation3, UnitQuaternion};
use semgraph::Label;
use semgraph::batch::for_each_frame;
use semgraph::kitti360::{
    Calibration, Drive, FramePoses, PlyWindow, WindowFile, WindowKind, write_camera_poses,
    write_imu_poses, write_ply_window,
};
use semgraph::math::Iso3;
use semgraph::voxel::voxel_centroids;
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::Mutex;

/// KITTI-360 instance ids hold a local id below 1000 (`semantic * 1000 + local`).
const LOCAL_INSTANCES: u16 = 1000;

/// Annotated points in the world, with their KITTI-360 labels.
type WorldPoints = Vec<([f32; 3], Label)>;

/// Options of [`simulate_kitti360`].
#[derive(Clone, Debug, PartialEq)]
pub struct Kitti360Options {
    /// The KITTI-360 root folder the drive is written into.
    pub root: PathBuf,
    /// The drive's folder name, e.g. `2013_05_28_drive_0003_sync`.
    pub drive: String,
    /// The world, sensor, body motion, frames, stride and worker threads (the output folder
    /// and sequence name are not used).
    pub simulation: SequenceOptions,
    /// Frames a window covers; 200 (KITTI-360's windows span about 200 m, a little more than
    /// 200 frames of the generated drive's 8 m/s).
    pub window_frames: usize,
    /// A static window is built from the scan at rest of every this many of its frames; 1,
    /// every frame (KITTI-360 accumulates every scan of a window).
    pub window_scan_every: usize,
    /// Voxel size of the static windows, in metres: one point per voxel and label; 0.1.
    pub window_voxel: f32,
}

impl Kitti360Options {
    /// Default options for `drive` in `root`, with `simulation`'s world and sensor.
    pub fn new(root: impl Into<PathBuf>, drive: &str, simulation: SequenceOptions) -> Self {
        Kitti360Options {
            root: root.into(),
            drive: drive.into(),
            simulation,
            window_frames: 200,
            window_scan_every: 1,
            window_voxel: 0.1,
        }
    }
}

/// What [`simulate_kitti360`] wrote.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Kitti360Report {
    /// Raw scans written by this run (those that existed are skipped).
    pub scans: usize,
    /// Windows written by this run, a static and a dynamic file each.
    pub windows: usize,
    /// Annotated points in the windows written.
    pub window_points: usize,
}

/// The settings a drive was simulated with (`data_poses/<drive>/semsim.json`).
#[derive(serde::Serialize)]
struct Kitti360Provenance {
    simulation: Provenance,
    calibration: [[f64; 12]; 2],
    window_frames: usize,
    window_scan_every: usize,
    window_voxel: f32,
}

/// The KITTI-360 class id of a SemanticKITTI class of the simulator: moving and parked
/// objects alike (KITTI-360 tells them apart by window, not by id), lane marking as road,
/// trunk as vegetation (KITTI-360 has no trunk class); 0 (unlabelled) for any other.
pub fn kitti360_class(semantic_kitti: u16) -> u16 {
    use class::*;
    match semantic_kitti {
        CAR | MOVING_CAR => 26,
        TRUCK | MOVING_TRUCK => 27,
        OTHER_VEHICLE | MOVING_OTHER_VEHICLE => 43, // unknown vehicle
        PERSON | MOVING_PERSON => 24,
        ROAD | LANE_MARKING => 7,
        SIDEWALK => 8,
        PARKING => 9,
        OTHER_GROUND => 6, // ground
        BUILDING => 11,
        FENCE => 13,
        VEGETATION | TRUNK => 21,
        TERRAIN => 22,
        POLE => 17,
        TRAFFIC_SIGN => 20,
        _ => 0,
    }
}

/// The simulator's calibration in KITTI-360's form: camera 0 is the trajectory's camera
/// (`cam0_to_velo` = `Tr^-1`), and the IMU frame has KITTI-360's axes (x forward, y right,
/// z down) with camera 0 1.58 m ahead of it and 0.65 m above, near KITTI-360's own
/// `image_00` line.
pub fn simulator_calibration(trajectory: &Trajectory) -> Calibration {
    // Columns: the camera's x (right), y (down) and z (forward) in the IMU frame.
    let axes = Matrix3::new(0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0);
    let cam0_to_pose = Iso3::from_parts(
        Translation3::new(1.58, 0.0, -0.65),
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(axes)),
    );
    Calibration::with_camera_0(trajectory.tr.inverse(), cam0_to_pose)
}

/// Simulates the frames of `trajectory` that `options.simulation` chooses and writes them as
/// the KITTI-360 drive `options.drive`: raw scans
/// (`data_3d_raw/<drive>/velodyne_points/data`), `poses.txt` and `cam0_to_world.txt` for
/// every frame of the trajectory, the calibration ([`simulator_calibration`]), and the
/// windows of `window_frames` consecutive frames from the first chosen frame to the last.
/// The IMU pose of a frame is its LiDAR pose times `lidar_to_pose^-1`, so that
/// [`Drive::lidar_poses`] gives back [`FrameSimulator::sensor_pose`].
///
/// Resumable: a scan, or a window whose static and dynamic files both exist, is skipped
/// (files are written atomically). A drive simulated with other settings is refused, and so
/// is a root another run is writing into. `progress` is called once per raw scan.
///
/// # Errors
/// [`Error::Config`] for invalid options; [`Error::Data`] when the drive name is not one
/// folder name, the drive holds other settings, or a file cannot be written.
pub fn simulate_kitti360(
    trajectory: &Trajectory,
    options: &Kitti360Options,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<Kitti360Report> {
    if options.window_frames == 0 || options.window_scan_every == 0 {
        return Err(Error::config(
            "kitti360 windows",
            "window_frames and window_scan_every must be at least 1",
        ));
    }
    if !(options.window_voxel.is_finite() && options.window_voxel > 0.0) {
        return Err(Error::config(
            "kitti360 windows",
            "window_voxel must be a positive length",
        ));
    }
    let drive = Drive::new(&options.root, &options.drive)?;
    let simulator = FrameSimulator::new(trajectory, &options.simulation)?;
    let _lock = semgraph::lock_output(&options.root)?;
    let calibration = simulator_calibration(trajectory);
    // `check_or_record` writes atomically, which creates the folder.
    let record = drive
        .imu_poses_file()
        .with_file_name(crate::sequence::SETTINGS_FILE);
    semgraph::settings::check_or_record(
        &record,
        &Kitti360Provenance {
            simulation: Provenance::of(trajectory, &options.simulation),
            calibration: [&calibration.cam0_to_velo, &calibration.cam0_to_pose]
                .map(semgraph::poses::pose_to_row),
            window_frames: options.window_frames,
            window_scan_every: options.window_scan_every,
            window_voxel: options.window_voxel,
        },
    )?;
    write_pose_files(&drive, &simulator, &calibration)?;

    let frames = options.simulation.frame_list(trajectory.len());
    let mut report = Kitti360Report::default();
    let (Some(&first), Some(&last)) = (frames.first(), frames.last()) else {
        return Ok(report);
    };
    for start in (first..=last).step_by(options.window_frames) {
        let end = (start + options.window_frames - 1).min(last);
        let window_frames: Vec<usize> = frames
            .iter()
            .copied()
            .filter(|f| (start..=end).contains(f))
            .collect();
        let paths = [WindowKind::Static, WindowKind::Dynamic].map(|kind| {
            drive
                .windows_dir(kind)
                .join(WindowFile::file_name(start, end))
        });
        let complete = paths.iter().all(|p| p.exists());
        let moving = Mutex::new(Vec::new());
        let scans = for_each_frame(&window_frames, options.simulation.jobs, progress, |frame| {
            let bin = drive.scan_file(frame);
            if complete && bin.exists() {
                return Ok::<_, Error>(None);
            }
            let sim = simulator.scan(frame);
            if !complete {
                let points = world_points(&sim, &simulator.sensor_pose(frame), is_moving);
                lock(&moving).push((frame, points));
            }
            if bin.exists() {
                return Ok(None);
            }
            sim.scan.write(&bin)?;
            Ok(Some(sim.scan.len()))
        })?;
        report.scans += scans.done;
        if complete {
            continue;
        }
        let dynamic = dynamic_window(by_frame(moving));
        let at_rest: Vec<usize> = (start..=end).step_by(options.window_scan_every).collect();
        let statics = static_window(&simulator, &at_rest, options)?;
        report.window_points += statics.xyz.len() + dynamic.xyz.len();
        write_ply_window(&paths[0], &statics)?;
        write_ply_window(&paths[1], &dynamic)?;
        report.windows += 1;
    }
    Ok(report)
}

/// Writes the calibration and, for every frame of the trajectory, its IMU and camera-0
/// poses.
fn write_pose_files(
    drive: &Drive,
    simulator: &FrameSimulator,
    calibration: &Calibration,
) -> Result<()> {
    let pose_to_lidar = calibration.lidar_to_pose().inverse();
    let imu: BTreeMap<usize, Iso3> = (0..simulator.len())
        .map(|frame| (frame, simulator.sensor_pose(frame) * pose_to_lidar))
        .collect();
    let imu = FramePoses::new(drive.imu_poses_file(), imu);
    calibration.write(&drive.cam_to_velo_file(), &drive.cam_to_pose_file())?;
    write_camera_poses(
        &drive.camera_poses_file(),
        &imu.then(&calibration.cam0_to_pose),
    )?;
    write_imu_poses(&drive.imu_poses_file(), &imu)?;
    Ok(())
}

/// Whether a SemanticKITTI class is a moving object.
fn is_moving(semantic_kitti: u16) -> bool {
    use class::*;
    matches!(
        semantic_kitti,
        MOVING_CAR | MOVING_PERSON | MOVING_TRUCK | MOVING_OTHER_VEHICLE
    )
}

/// The points of a scan whose class `keep` accepts, moved into the world by `pose`, with
/// their KITTI-360 labels (the local instance id taken modulo 1000).
fn world_points(
    sim: &crate::SimulatedScan,
    pose: &Iso3,
    keep: impl Fn(u16) -> bool,
) -> WorldPoints {
    sim.scan
        .xyz
        .iter()
        .zip(&sim.labels)
        .filter(|(_, label)| keep(label.semantic()))
        .map(|(p, label)| {
            let q = pose * Point3::from(p.map(f64::from));
            let kitti360 = Label::new(
                kitti360_class(label.semantic()),
                label.instance() % LOCAL_INSTANCES,
            );
            ([q.x, q.y, q.z].map(|v| v as f32), kitti360)
        })
        .collect()
}

/// A static window: the static points of the scans at rest of `frames`, in frame order, one
/// point per voxel and label.
fn static_window(
    simulator: &FrameSimulator,
    frames: &[usize],
    options: &Kitti360Options,
) -> Result<PlyWindow> {
    let scans = Mutex::new(Vec::new());
    for_each_frame(frames, options.simulation.jobs, &|_| {}, |frame| {
        let sim = simulator.scan_at_rest(frame);
        let points = world_points(&sim, &simulator.sensor_pose(frame), |c| !is_moving(c));
        lock(&scans).push((frame, points));
        Ok::<_, Error>(Some(0))
    })?;
    let points = by_frame(scans).into_iter().flat_map(|(_, points)| points);
    let (xyz, labels) = voxel_centroids(points, options.window_voxel)
        .into_iter()
        .unzip();
    Ok(PlyWindow {
        xyz,
        labels,
        timestamps: None,
    })
}

/// A dynamic window: each frame's moving points (`frames` in frame order), stamped with
/// the frame.
fn dynamic_window(frames: Vec<(usize, WorldPoints)>) -> PlyWindow {
    let mut window = PlyWindow::default();
    let mut stamps = Vec::new();
    for (frame, points) in frames {
        for (p, label) in points {
            window.xyz.push(p);
            window.labels.push(label);
            stamps.push(frame as i64);
        }
    }
    window.timestamps = Some(stamps);
    window
}

/// What the workers collected frame by frame, in frame order (they push in any order).
fn by_frame<T>(collected: Mutex<Vec<(usize, T)>>) -> Vec<(usize, T)> {
    let mut frames = collected.into_inner().unwrap_or_else(|e| e.into_inner());
    frames.sort_by_key(|(frame, _)| *frame);
    frames
}

/// Locks a mutex, taking its value even if a worker panicked while holding it.
fn lock<T>(mutex: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    mutex.lock().unwrap_or_else(|e| e.into_inner())
}
