//! KITTI's ground truth levelled: two visits of a place at one height, every step's climb
//! kept within a grade of a few per cent.

use crate::shared_kitti;
use semgraph::math::Iso3;
use semsim::{Trajectory, TrajectorySource};

/// For every fifth frame whose nearest frame more than 50 before it is within 3 m in the
/// plane, the height between the two (LiDAR poses, z up).
fn revisit_heights(lidar: &[Iso3]) -> Vec<f64> {
    let t: Vec<_> = lidar.iter().map(|p| p.translation.vector).collect();
    (51..t.len())
        .step_by(5)
        .filter_map(|i| {
            let planar = |j: usize| (t[i].x - t[j].x).hypot(t[i].y - t[j].y);
            let j = (0..i - 50).min_by(|&a, &b| planar(a).total_cmp(&planar(b)))?;
            (planar(j) <= 3.0).then(|| (t[i].z - t[j].z).abs())
        })
        .collect()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

#[test]
fn kitti_revisits_are_levelled_to_one_height() {
    let Some(kitti) = shared_kitti() else {
        return;
    };
    for sequence in ["00", "02", "05", "08", "09"] {
        let recorded = Trajectory::kitti(&kitti, sequence).unwrap();
        let levelled = Trajectory::load(&TrajectorySource::Kitti(kitti.clone()), sequence).unwrap();
        assert!(levelled.name.contains("levelled"), "{}", levelled.name);
        let (before, after) = (recorded.lidar_poses(), levelled.lidar_poses());
        let (dz_before, dz_after) = (revisit_heights(&before), revisit_heights(&after));
        // The added grade, over the steps of at least 0.3 m.
        let mut added: Vec<f64> = before
            .windows(2)
            .zip(after.windows(2))
            .filter_map(|(b, a)| {
                let step = b[1].translation.vector - b[0].translation.vector;
                let length = step.x.hypot(step.y);
                let climb = |p: &[Iso3]| p[1].translation.vector.z - p[0].translation.vector.z;
                (length >= 0.3).then(|| (climb(a) - climb(b)).abs() / length)
            })
            .collect();
        added.sort_by(f64::total_cmp);
        let p99 = added[added.len() * 99 / 100];
        eprintln!(
            "KITTI {sequence}: {} revisit frames, median height between visits {:.2} m -> {:.3} m \
             (max {:.2} -> {:.2}); added grade p99 {:.2}%",
            dz_before.len(),
            median(dz_before.clone()),
            median(dz_after.clone()),
            dz_before.iter().copied().fold(0.0, f64::max),
            dz_after.iter().copied().fold(0.0, f64::max),
            100.0 * p99
        );
        assert!(median(dz_after) < 0.05, "{sequence}");
        // 09's end is 3.1-3.2 m below its start as recorded; levelled, within centimetres.
        if sequence == "09" {
            assert!(median(dz_before) > 3.0);
        }
        // Only the heights move (to 0.1 mm, the camera-LiDAR round trip rounding).
        for (b, a) in before.iter().zip(&after) {
            let d = b.translation.vector - a.translation.vector;
            let turn = b.rotation.angle_to(&a.rotation);
            let planar = d.x.hypot(d.y);
            assert!(planar < 1e-4 && turn < 1e-6, "{planar} m, {turn} rad");
        }
        // 08's first 100 m climb 16 m by its GPS and are levelled against a second pass
        // that climbs 1 m there: a steeper correction than anywhere else.
        assert!(
            p99 < if sequence == "08" { 0.08 } else { 0.02 },
            "{sequence}: {p99}"
        );
    }
}

#[test]
fn a_drive_that_never_comes_back_keeps_its_name_and_poses() {
    let Some(kitti) = shared_kitti() else {
        return;
    };
    let recorded = Trajectory::kitti(&kitti, "01").unwrap();
    let levelled = Trajectory::load(&TrajectorySource::Kitti(kitti), "01").unwrap();
    assert_eq!(recorded, levelled);
}
