//! Resource bounds: a 2 GB label file and a scan beyond `MAX_SCAN_POINTS` (or of 2 GB) are
//! refused without being read; a scan of 10,000 instances becomes a 10,000-node graph, and
//! that graph is scored, within stated peak RSS (measured with `/usr/bin/time`, figures in
//! FUZZING.md); the same with 10 million points.
//!
//! The 10-million-point test writes 200 MB to the temporary folder (about 10 s):
//! `cargo test -p xtask --test it resource_bounds -- --ignored --nocapture`.

use crate::common::write_dataset;
use semgraph::dataset::SequenceDir;
use semgraph::labels::write_labels;
use semgraph::{Label, Scan};
use std::path::Path;
use std::process::Command;

/// Runs xtask with `args` under `/usr/bin/time`; returns (success, stderr, peak RSS in MiB),
/// or `None` when `/usr/bin/time` is missing.
fn with_peak_rss(args: &[&str]) -> Option<(bool, String, f64)> {
    let time = Path::new("/usr/bin/time");
    if !time.is_file() {
        eprintln!("skipping the RSS figure: no /usr/bin/time");
        return None;
    }
    let out = Command::new(time)
        .args(["-f", "peak-rss-kib %M"])
        .arg(env!("CARGO_BIN_EXE_xtask"))
        .args(args)
        // Symbolising an error's backtrace loads the debug info (~250 MiB): not the reader.
        .env_remove("RUST_BACKTRACE")
        .env_remove("RUST_LIB_BACKTRACE")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    let kib: f64 = err
        .lines()
        .rev()
        .find_map(|l| l.strip_prefix("peak-rss-kib "))
        .and_then(|v| v.trim().parse().ok())
        .expect("the RSS line of /usr/bin/time");
    Some((out.status.success(), err, kib / 1024.0))
}

/// `graphs` of sequence `00` of `data` into `out`, as [`with_peak_rss`].
fn graphs_with_peak_rss(data: &Path, out: &Path) -> Option<(bool, String, f64)> {
    let words = ["--dataset", s(data), "--sequence", "00", "--out", s(out)];
    with_peak_rss(&[&["graphs"][..], &words].concat())
}

fn s(p: &Path) -> &str {
    p.to_str().expect("temp paths are UTF-8")
}

/// Sequence 00 of one frame under `data` whose file `file` (of the frame's scan or labels)
/// is made sparse and `len` bytes long; `graphs` on it must fail naming the file with
/// `expected`, without reading it (peak RSS under 64 MiB).
fn sparse_file_is_refused(file: fn(&SequenceDir) -> std::path::PathBuf, len: u64, expected: &str) {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    write_dataset(&data, "00", 1);
    let path = file(&SequenceDir::new(&data, "00"));
    // Sparse: `len` bytes long, no disk blocks.
    let f = std::fs::OpenOptions::new().write(true).open(&path).unwrap();
    f.set_len(len).unwrap();
    drop(f);
    let out = dir.path().join("graphs");
    let Some((ok, err, mib)) = graphs_with_peak_rss(&data, &out) else {
        return;
    };
    let name = path.file_name().unwrap().to_str().unwrap();
    assert!(!ok, "a {len}-byte {name} was accepted");
    assert!(err.contains(name) && err.contains(expected), "{err}");
    eprintln!("{len}-byte {name}: refused, peak RSS {mib:.1} MiB");
    assert!(mib < 64.0, "peak RSS {mib:.1} MiB: {name} was read");
}

#[test]
fn a_two_gigabyte_label_file_is_refused_without_being_read() {
    sparse_file_is_refused(|s| s.labels(0), 2 << 30, "536870912 labels for 600 points");
}

#[test]
fn a_scan_beyond_the_point_bound_is_refused_without_being_read() {
    let max = semgraph::scan::MAX_SCAN_POINTS;
    let expected = format!("{} points, more than the {max} a scan may hold", max + 1);
    sparse_file_is_refused(|s| s.velodyne(0), (max as u64 + 1) * 16, &expected);
    // A 2 GiB scan (134 million points) is refused the same way.
    sparse_file_is_refused(|s| s.velodyne(0), 2 << 30, "134217728 points");
}

/// Frame 0 of sequence 00 under `data`: a 100 x 100 grid of cars 4 m apart, each a
/// `side` x `side` x `side` lattice of points 0.15 m apart, each its own instance (10,000
/// instances, `side`³ points each; at least 21 make a node).
fn write_car_grid(data: &Path, side: u32) {
    let seq = SequenceDir::new(data, "00");
    write_dataset(data, "00", 1);
    let per_car = side.pow(3);
    let (mut xyz, mut labels) = (Vec::with_capacity(10_000 * per_car as usize), Vec::new());
    for car in 0..10_000u32 {
        let (cx, cy) = (
            (car % 100) as f32 * 4.0 - 200.0,
            (car / 100) as f32 * 4.0 - 200.0,
        );
        for p in 0..per_car {
            let (i, j, k) = (p % side, (p / side) % side, p / (side * side));
            xyz.push([
                cx + i as f32 * 0.15,
                cy + j as f32 * 0.15,
                k as f32 * 0.15 - 1.5,
            ]);
        }
        let instance = u16::try_from(car + 1).unwrap();
        labels.extend(std::iter::repeat_n(
            Label::new(10, instance),
            per_car as usize,
        ));
    }
    let scan = Scan {
        remission: vec![0.3; xyz.len()],
        xyz,
    };
    scan.write(&seq.velodyne(0)).unwrap();
    write_labels(&seq.labels(0), &labels).unwrap();
}

/// `graphs` on [`write_car_grid`]'s frame: a 10,000-node graph within `max_mib` of peak RSS;
/// then that graph, twice, as a pair scored with the released SGPR checkpoint (sampled to
/// its 100 nodes) within 1 GiB.
fn ten_thousand_nodes(side: u32, max_mib: f64) {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    write_car_grid(&data, side);
    let out = dir.path().join("graphs");
    let Some((ok, err, mib)) = graphs_with_peak_rss(&data, &out) else {
        return;
    };
    assert!(ok, "{err}");
    let path = out.join("00/000000.json");
    let graph = semgraph::graph_file::read_graph(&path).unwrap();
    eprintln!(
        "{} points: {} nodes, {} edges, peak RSS {mib:.0} MiB",
        10_000 * side.pow(3),
        graph.nodes.len(),
        graph.edges.len()
    );
    assert_eq!(graph.nodes.len(), 10_000);
    assert!(mib < max_mib, "peak RSS {mib:.0} MiB");

    let Some(sgpr) = semgraph::shared::shared_path_for_test("reference/checkpoints/sgpr_model.pth")
    else {
        return;
    };
    let json = std::fs::read_to_string(&path).unwrap();
    let pairs = dir.path().join("pairs.json");
    let pair = format!("{{\"pairs\": [{{\"graph_1\": {json}, \"graph_2\": {json}}}]}}");
    std::fs::write(&pairs, pair).unwrap();
    let scores = dir.path().join("scores.json");
    let args = [
        "score",
        "--model",
        "sgpr",
        "--checkpoint",
        s(&sgpr),
        "--pairs",
        s(&pairs),
    ];
    let args: Vec<&str> = args.into_iter().chain(["--out", s(&scores)]).collect();
    let (ok, err, mib) = with_peak_rss(&args).unwrap();
    assert!(ok, "{err}");
    let scored: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&scores).unwrap()).unwrap();
    let score = &scored["scores"][0];
    eprintln!("a pair of 10,000-node graphs scored ({score}), peak RSS {mib:.0} MiB");
    assert!(score.as_f64().is_some_and(f64::is_finite), "{scored}");
    assert!(mib < 1024.0, "peak RSS {mib:.0} MiB");
}

#[test]
fn a_ten_thousand_node_graph_is_built_and_scored() {
    // 27 points a car: 270,000 points, a 4 MB scan.
    ten_thousand_nodes(3, 256.0);
}

#[test]
#[ignore = "writes 200 MB to the temporary folder; run with --ignored"]
fn ten_million_points_in_ten_thousand_instances() {
    // 1,000 points a car. The scan is 160 MB on disk.
    ten_thousand_nodes(10, 1024.0);
}
