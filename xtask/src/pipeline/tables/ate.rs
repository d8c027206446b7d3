//! The odometry and loop-closure tables: ATE (RMSE of positions after an SE(3) alignment,
//! metres) per driven sequence and the speed of each system, beside the paper's (real
//! KITTI, whole sequences, an i7-7700HQ).

use super::super::trajectories::{FALSE_LOOP_M, System, TrajectoryMeasurement};
use super::super::vsg_scorer::{vsg_loop_search, vsg_slam_config};
use semeval::paper::PaperTable;
use semeval::table::{Column, Table};
use semgat::vsg::VsgConfig;
use semreg::LoopClosureConfig;

/// The speed column.
const SPEED: &str = "scans/s";

/// A row of an ATE table: our name, the paper's row it is compared with, the system.
type Row = (&'static str, &'static str, System);

/// The odometry table (the systems' odometry before loop closure).
pub fn odometry_table(measured: &[TrajectoryMeasurement], paper: &PaperTable) -> Table {
    let mut t = ate_table(
        "Odometry ATE (m)",
        measured,
        paper,
        &[
            ("F-LOAM-like (semantics off)", "F-LOAM", System::IscLoam),
            ("Ours", "Ours-odometry", System::Ours),
            ("VSG (semantic odometry)", "Ours-odometry", System::Vsg),
        ],
        |m| m.ate_odometry,
    );
    t.push_note(
        "F-LOAM-like: the same edge and plane registration without class removal, \
         same-label matching or class weights.",
    );
    t
}

/// The loop-closure table (the systems' loop-closed trajectories).
pub fn loop_closure_table(measured: &[TrajectoryMeasurement], paper: &PaperTable) -> Table {
    let mut t = ate_table(
        "Loop-closure ATE (m)",
        measured,
        paper,
        &[
            (
                "ISC-LOAM-like (semantics off, ISC)",
                "ISC-LOAM",
                System::IscLoam,
            ),
            ("Ours", "Ours", System::Ours),
            ("VSG", "Ours", System::Vsg),
        ],
        |m| m.ate_loop_closure,
    );
    let loops: Vec<String> = sequences(measured)
        .iter()
        .map(|s| {
            let count = |system: System| {
                measured
                    .iter()
                    .find(|m| &m.sequence == s && m.system == system.id())
                    .map_or("-".to_string(), |m| {
                        format!("{} ({} false)", m.loops, m.false_loops)
                    })
            };
            let counts: Vec<String> = System::ALL.iter().map(|&system| count(system)).collect();
            format!("{s} {}", counts.join(" / "))
        })
        .collect();
    let published = LoopClosureConfig::default();
    let mut vsg = published;
    vsg_loop_search(&mut vsg);
    t.push_note(format!(
        "Loops accepted (ISC-LOAM-like / ours / VSG), with those whose frames are more than \
         {FALSE_LOOP_M} m apart in the ground truth (false): {}. Ours detects with the \
         paper's model trained by this run (its top 3 candidates at {} or more: the threshold \
         of its max F1 on the validation sequence, at most the published 0.999); ISC with \
         Intensity Scan Context (similarity {} or more); VSG among every keyframe more than \
         {} m of travel back (its best candidate at {} or more: the threshold of its max F1 \
         on the validation sequence's true revisits; a revisit counted within {} m in 3-D, \
         the false-loop distance less ten of its distance sigmas, against the protocols' {} m \
         in the plane), the registration started from its match. All verify a candidate by \
         the same registration, which must leave at least {:.0}% of the query's features \
         inliers and a mean residual of at most {} m ({} m for \
         VSG); after a loop, a system queries no keyframe for the next {} ({} for VSG).",
        loops.join(", "),
        threshold(measured, System::Ours),
        threshold(measured, System::IscLoam),
        vsg.min_travel,
        threshold(measured, System::Vsg),
        vsg_slam_config().revisit_radius,
        VsgConfig::semantic_kitti().revisit_radius,
        published.fitness.min_inlier_ratio * 100.0,
        published.fitness.max_mean_residual,
        vsg.fitness.max_mean_residual,
        published.cooldown_keyframes,
        vsg.cooldown_keyframes,
    ));
    t
}

/// The detection threshold `system` ran with (the same on every sequence).
fn threshold(measured: &[TrajectoryMeasurement], system: System) -> String {
    measured
        .iter()
        .find(|m| m.system == system.id())
        .map_or("-".into(), |m| format!("{:.4}", m.score_threshold))
}

/// The driven sequences, in the order measured.
fn sequences(measured: &[TrajectoryMeasurement]) -> Vec<String> {
    let mut names: Vec<String> = Vec::new();
    for m in measured {
        if !names.contains(&m.sequence) {
            names.push(m.sequence.clone());
        }
    }
    names
}

/// A table of `ate` per sequence and the speed over all of them, one row per system.
fn ate_table(
    title: &str,
    measured: &[TrajectoryMeasurement],
    paper: &PaperTable,
    rows: &[Row],
    ate: fn(&TrajectoryMeasurement) -> f64,
) -> Table {
    let mut t = Table::new(title, "system");
    let names = sequences(measured);
    for s in &names {
        t.push_column(Column::compared(s));
    }
    t.push_column(Column::plain(SPEED).with_decimals(1));
    for &(row, paper_row, system) in rows {
        t.row_mut(row);
        let mine: Vec<&TrajectoryMeasurement> = measured
            .iter()
            .filter(|m| m.system == system.id())
            .collect();
        for m in &mine {
            t.set_ours(row, &m.sequence, ate(m));
        }
        for s in &names {
            if let Some(v) = paper.value(paper_row, s) {
                t.set_paper(row, s, v);
            }
        }
        let frames: usize = mine.iter().map(|m| m.frames).sum();
        let seconds: f64 = mine
            .iter()
            .map(|m| m.frames as f64 / m.scans_per_second)
            .sum();
        if frames > 0 {
            t.set_ours(row, SPEED, frames as f64 / seconds);
        }
    }
    let driven: Vec<String> = names
        .iter()
        .filter_map(|s| {
            let m = measured.iter().find(|m| &m.sequence == s)?;
            Some(format!("{s} ({} frames)", m.frames))
        })
        .collect();
    t.push_note(format!(
        "Driven: {}, every frame from the first. Speed: frames per second of each system's \
         own work (producing the scans excluded), wall clock, each system on a thread of its \
         own while the scans are produced on a third. The paper's: real KITTI, whole \
         sequences{}.",
        driven.join(", "),
        paper
            .speed
            .as_deref()
            .map_or(String::new(), |s| format!("; {s}"))
    ));
    t
}
