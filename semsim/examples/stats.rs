//! Simulates some frames of a sequence and prints points, class mix, graph nodes (per scan
//! and per node class) and time per scan:
//! `cargo run -p semsim --release --example stats -- [SEQ] [STRIDE] [COUNT] [PHENOMENA] [SEED]`
//! (PHENOMENA: `all` (default), `none` or a list such as `ray-drop,terrain`; SEED: the
//! world's, 0 by default; `VERBOSE=1` prints every scan).

use semgraph::{ClassMap, GraphConfig, LabelledScan, build_graph};
use semsim::{
    Phenomenon, SensorPath, SequenceOptions, Trajectory, TrajectorySource, World, simulate_sweep,
};
use std::collections::BTreeMap;
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let seq = args.get(1).map_or("00", String::as_str);
    let stride: usize = args.get(2).map_or(Ok(10), |s| s.parse())?;
    let count: usize = args.get(3).map_or(Ok(usize::MAX), |s| s.parse())?;
    let on = Phenomenon::parse_list(args.get(4).map_or("all", String::as_str))?;
    let mut options = SequenceOptions::new("unused", seq);
    options.set_phenomena(&on);
    options.world.seed = args.get(5).map_or(Ok(0), |s| s.parse())?;
    let shared = semgraph::shared::shared_dir();
    let source = if shared.join("kitti/poses").is_dir() {
        TrajectorySource::Kitti(shared.join("kitti"))
    } else {
        TrajectorySource::Generated
    };
    let trajectory = Trajectory::load(&source, seq)?;
    let lidar = &options.lidar;
    let poses = trajectory.lidar_poses();
    let t0 = Instant::now();
    let world = World::new(&poses, lidar.mount_height, options.world.clone());
    let path = SensorPath::new(&trajectory, &options.body_motion, 0);
    println!(
        "{}: {} poses, world in {:.2?}",
        trajectory.name,
        poses.len(),
        t0.elapsed()
    );
    let map = ClassMap::semantic_kitti();
    let config = GraphConfig::default();
    let mut class_points: BTreeMap<u16, usize> = BTreeMap::new();
    let (mut total_points, mut total_nodes, mut n, mut sim_time) = (0usize, 0usize, 0usize, 0f64);
    let (mut min_pts, mut max_pts, mut min_nodes, mut max_nodes) = (usize::MAX, 0, usize::MAX, 0);
    let mut node_hist = [0usize; 10];
    let mut nodes_per_scan: Vec<usize> = Vec::new();
    let mut class_nodes: BTreeMap<&str, usize> = BTreeMap::new();
    for frame in (0..poses.len()).step_by(stride).take(count) {
        let t = Instant::now();
        let sim = simulate_sweep(&world, lidar, &path, frame, frame as u64);
        sim_time += t.elapsed().as_secs_f64();
        for l in &sim.labels {
            *class_points.entry(l.semantic()).or_default() += 1;
        }
        let scan = LabelledScan {
            scan: sim.scan,
            labels: sim.labels,
            dropped_non_finite: 0,
        };
        let graph = build_graph(&scan, &config, None);
        let (p, k) = (scan.scan.len(), graph.nodes.len());
        total_points += p;
        total_nodes += k;
        n += 1;
        min_pts = min_pts.min(p);
        max_pts = max_pts.max(p);
        min_nodes = min_nodes.min(k);
        max_nodes = max_nodes.max(k);
        node_hist[(k / 10).min(9)] += 1;
        nodes_per_scan.push(k);
        let mut per: BTreeMap<&str, usize> = BTreeMap::new();
        for node in &graph.nodes {
            *per.entry(&map.node_classes()[usize::from(node.class)].name)
                .or_default() += 1;
        }
        for (&c, &m) in &per {
            *class_nodes.entry(c).or_default() += m;
        }
        if std::env::var("VERBOSE").is_ok() {
            println!("frame {frame}: {p} points, {k} nodes {per:?}");
        }
    }
    println!(
        "{n} scans: points mean {} (min {min_pts}, max {max_pts}); nodes mean {:.1} (min {min_nodes}, max {max_nodes}); {:.3} s/scan ({:.2} scans/s, one core)",
        total_points / n.max(1),
        total_nodes as f64 / n.max(1) as f64,
        sim_time / n.max(1) as f64,
        n as f64 / sim_time
    );
    println!("nodes per scan histogram (0-9, 10-19, ...): {node_hist:?}");
    nodes_per_scan.sort_unstable();
    let share = |lo: usize, hi: usize| {
        let k = nodes_per_scan
            .iter()
            .filter(|&&k| (lo..=hi).contains(&k))
            .count();
        100.0 * k as f64 / n.max(1) as f64
    };
    println!(
        "nodes median {}; {:.0}% in 20-70, {:.0}% in 30-40",
        nodes_per_scan.get(n / 2).copied().unwrap_or(0),
        share(20, 70),
        share(30, 40)
    );
    let mut by_class: Vec<(&str, usize)> = class_nodes.into_iter().collect();
    by_class.sort_by_key(|x| std::cmp::Reverse(x.1));
    for (c, k) in by_class {
        println!(
            "  nodes {c:<14} {:5.1} per scan",
            k as f64 / n.max(1) as f64
        );
    }
    let mut mix: Vec<(u16, usize)> = class_points.into_iter().collect();
    mix.sort_by_key(|x| std::cmp::Reverse(x.1));
    for (c, k) in mix {
        let name = map
            .raw_classes()
            .iter()
            .find(|r| r.id == c)
            .map_or("?", |r| r.name.as_str());
        println!(
            "  {c:>3} {name:<22} {:5.1}%",
            100.0 * k as f64 / total_points.max(1) as f64
        );
    }
    Ok(())
}
