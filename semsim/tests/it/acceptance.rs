//! The figures of a suburban KITTI scan: points, class mix, graph nodes.

use crate::{Simulation, kitti_00};
use semgraph::{ClassMap, GraphConfig, LabelledScan, build_graph};
use semsim::LidarConfig;
use std::collections::BTreeMap;

/// Points per scan, the class mix and nodes per scan over `frames` of sequence 00.
fn figures(
    trajectory: &semsim::Trajectory,
    frames: &[usize],
) -> (Vec<usize>, BTreeMap<u16, usize>, Vec<usize>) {
    let simulation = Simulation::new(trajectory, LidarConfig::hdl64());
    let (mut points, mut mix, mut nodes) = (Vec::new(), BTreeMap::new(), Vec::new());
    for &f in frames.iter().filter(|&&f| f < trajectory.len()) {
        let sim = simulation.scan(f);
        for l in &sim.labels {
            *mix.entry(l.semantic()).or_insert(0) += 1;
        }
        points.push(sim.scan.len());
        let scan = LabelledScan {
            scan: sim.scan,
            labels: sim.labels,
            dropped_non_finite: 0,
        };
        nodes.push(build_graph(&scan, &GraphConfig::default(), None).len());
    }
    (points, mix, nodes)
}

/// The seven largest classes must be suburban ones.
fn check_mix(mix: &BTreeMap<u16, usize>) {
    let map = ClassMap::semantic_kitti();
    let mut by_size: Vec<(u16, usize)> = mix.iter().map(|(&c, &n)| (c, n)).collect();
    by_size.sort_by_key(|x| std::cmp::Reverse(x.1));
    let total: usize = by_size.iter().map(|x| x.1).sum();
    let names: Vec<String> = by_size
        .iter()
        .take(7)
        .map(|(c, n)| {
            let name = map
                .raw_classes()
                .iter()
                .find(|r| r.id == *c)
                .map_or("?", |r| &r.name);
            format!("{name} {:.1}%", 100.0 * *n as f64 / total as f64)
        })
        .collect();
    eprintln!("class mix: {names:?}");
    // vegetation, building, road, sidewalk, car, terrain, fence (and parking strips)
    let suburban = [70, 50, 40, 48, 10, 72, 51, 44];
    for (c, _) in by_size.iter().take(7) {
        assert!(
            suburban.contains(c),
            "class {c} among the largest: {names:?}"
        );
    }
    for c in [70, 50, 40, 48, 10, 72, 51] {
        let share = mix.get(&c).copied().unwrap_or(0) as f64 / total as f64;
        assert!(share > 0.02, "class {c} only {share:.3}");
    }
}

#[test]
fn a_few_scans_of_00_look_suburban() {
    let Some(trajectory) = kitti_00() else { return };
    let (points, mix, nodes) = figures(&trajectory, &[0, 900, 1800, 2700, 3600]);
    eprintln!("points {points:?}, nodes {nodes:?}");
    assert!(
        points.iter().all(|p| (60_000..=140_000).contains(p)),
        "{points:?}"
    );
    assert!(nodes.iter().all(|n| (15..=80).contains(n)), "{nodes:?}");
    let mean = nodes.iter().sum::<usize>() as f64 / nodes.len() as f64;
    assert!((20.0..=70.0).contains(&mean), "{mean}");
    check_mix(&mix);
}

/// The full acceptance check: every 10th frame of 00 (455 scans; about a minute in
/// release). `cargo test -p semsim --release --test it -- --ignored --nocapture`
#[test]
#[ignore]
fn every_10th_frame_of_00() {
    let Some(trajectory) = kitti_00() else { return };
    let frames: Vec<usize> = (0..4541).step_by(10).collect();
    let (points, mix, nodes) = figures(&trajectory, &frames);
    let n = points.len() as f64;
    let mut sorted = nodes.clone();
    sorted.sort_unstable();
    let in_30_40 = nodes.iter().filter(|&&k| (30..=40).contains(&k)).count();
    let in_20_70 = nodes.iter().filter(|&&k| (20..=70).contains(&k)).count();
    eprintln!(
        "{} scans: points mean {:.0} min {} max {}; nodes mean {:.1} median {} min {} max {}; \
         {:.0}% in 20-70, {:.0}% in 30-40",
        points.len(),
        points.iter().sum::<usize>() as f64 / n,
        points.iter().min().unwrap(),
        points.iter().max().unwrap(),
        nodes.iter().sum::<usize>() as f64 / n,
        sorted[sorted.len() / 2],
        sorted[0],
        sorted[sorted.len() - 1],
        100.0 * in_20_70 as f64 / n,
        100.0 * in_30_40 as f64 / n,
    );
    assert!(points.iter().all(|p| (60_000..=140_000).contains(p)));
    assert_eq!(in_20_70, nodes.len(), "every scan has 20-70 nodes");
    let median = sorted[sorted.len() / 2];
    assert!((30..=40).contains(&median), "median {median} nodes");
    check_mix(&mix);
}
