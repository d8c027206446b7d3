//! The same place looks the same on a revisit; places 50 m apart look different.
//!
//! Graphs are compared as a descriptor sees them, in their own sensor frames with only the
//! heading difference removed: a node of one scan matches a node of the other of the same
//! class whose centroid is within 2.5 m (one-to-one, greedy by distance).

use crate::{Simulation, kitti_00};
use nalgebra::Vector3;
use semgraph::math::Iso3;
use semgraph::{GraphConfig, LabelledScan, SemanticGraph, build_graph};
use semsim::LidarConfig;

fn graph(simulation: &Simulation, frame: usize) -> SemanticGraph {
    let sim = simulation.scan(frame);
    let scan = LabelledScan {
        scan: sim.scan,
        labels: sim.labels,
        dropped_non_finite: 0,
    };
    build_graph(&scan, &GraphConfig::default(), None)
}

/// Dice coefficient of one-to-one node matches, `b` rotated by `yaw` into `a`'s heading.
fn match_rate(a: &SemanticGraph, b: &SemanticGraph, yaw: f32, tol: f32) -> f64 {
    let (s, c) = yaw.sin_cos();
    let mut pairs: Vec<(f32, usize, usize)> = Vec::new();
    for (i, na) in a.nodes.iter().enumerate() {
        for (j, nb) in b.nodes.iter().enumerate() {
            if na.class != nb.class {
                continue;
            }
            let p = nb.centroid;
            let (x, y) = (c * p.x - s * p.y, s * p.x + c * p.y);
            let d = (x - na.centroid.x).hypot(y - na.centroid.y);
            if d < tol {
                pairs.push((d, i, j));
            }
        }
    }
    pairs.sort_by(|x, y| x.0.total_cmp(&y.0));
    let (mut used_a, mut used_b) = (vec![false; a.len()], vec![false; b.len()]);
    let mut matches = 0;
    for (_, i, j) in pairs {
        if !used_a[i] && !used_b[j] {
            used_a[i] = true;
            used_b[j] = true;
            matches += 1;
        }
    }
    2.0 * matches as f64 / (a.len() + b.len()).max(1) as f64
}

fn yaw_between(a: &Iso3, b: &Iso3) -> f32 {
    let rel = a.inverse() * b;
    let x = rel.rotation * Vector3::x();
    x.y.atan2(x.x) as f32
}

fn distance(a: &Iso3, b: &Iso3) -> f64 {
    let d = a.translation.vector - b.translation.vector;
    d.x.hypot(d.y)
}

/// Revisit pairs (more than 60 s apart) 1.5-2.5 m apart, spread over the sequence.
fn revisit_pairs(poses: &[Iso3], n: usize) -> Vec<(usize, usize)> {
    let mut pairs: Vec<(usize, usize)> = Vec::new();
    for i in (0..poses.len()).step_by(7) {
        if pairs.last().is_some_and(|&(p, _)| i < p + 400) {
            continue;
        }
        let found = (i + 600..poses.len())
            .step_by(1)
            .find(|&j| (1.5..2.5).contains(&distance(&poses[i], &poses[j])));
        if let Some(j) = found {
            pairs.push((i, j));
        }
        if pairs.len() == n {
            break;
        }
    }
    pairs
}

#[test]
fn revisits_share_nodes_and_distant_places_do_not() {
    let Some(trajectory) = kitti_00() else { return };
    let poses = trajectory.lidar_poses();
    let simulation = Simulation::new(&trajectory, LidarConfig::hdl64());
    let near = revisit_pairs(&poses, 3);
    assert_eq!(near.len(), 3, "sequence 00 has revisits");
    let mut near_rates = Vec::new();
    let mut far_rates = Vec::new();
    for &(i, j) in &near {
        let (gi, gj) = (graph(&simulation, i), graph(&simulation, j));
        near_rates.push(match_rate(&gi, &gj, yaw_between(&poses[i], &poses[j]), 2.5));
        // The place 50 m further along the first visit.
        let k = (i..poses.len())
            .find(|&k| distance(&poses[i], &poses[k]) >= 50.0)
            .expect("50 m further");
        let gk = graph(&simulation, k);
        far_rates.push(match_rate(&gi, &gk, yaw_between(&poses[i], &poses[k]), 2.5));
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    eprintln!(
        "node match rate: revisits at 2 m {near_rates:.2?}, places 50 m apart {far_rates:.2?}"
    );
    assert!(mean(&near_rates) > 0.6, "{near_rates:?}");
    assert!(mean(&far_rates) < 0.25, "{far_rates:?}");
    assert!(near_rates.iter().zip(&far_rates).all(|(n, f)| n > f));
}
