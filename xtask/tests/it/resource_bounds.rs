//! Resource bounds: a 2 GB label file is refused without being read; a scan of 10 million
//! points in 10,000 instances becomes a 10,000-node graph, and that graph is scored, within
//! stated peak RSS (measured with `/usr/bin/time`, figures in FUZZING.md).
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

#[test]
fn a_two_gigabyte_label_file_is_refused_without_being_read() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    write_dataset(&data, "00", 1);
    let label = SequenceDir::new(&data, "00").labels(0);
    // Sparse: 2 GiB long, no disk blocks.
    let file = std::fs::OpenOptions::new()
        .write(true)
        .open(&label)
        .unwrap();
    file.set_len(2 << 30).unwrap();
    drop(file);
    let out = dir.path().join("graphs");
    let Some((ok, err, mib)) = graphs_with_peak_rss(&data, &out) else {
        return;
    };
    assert!(!ok, "a 2 GiB label file for 600 points was accepted");
    assert!(
        err.contains("000000.label") && err.contains("536870912 labels for 600 points"),
        "{err}"
    );
    eprintln!("2 GiB label file: refused, peak RSS {mib:.1} MiB");
    assert!(mib < 64.0, "peak RSS {mib:.1} MiB: the label file was read");
}

#[test]
#[ignore = "writes 200 MB to the temporary folder; run with --ignored"]
fn ten_million_points_in_ten_thousand_instances() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    let seq = SequenceDir::new(&data, "00");
    write_dataset(&data, "00", 1);
    // A 100 x 100 grid of cars 4 m apart, 1000 points each (a 10 x 10 x 10 lattice).
    let (mut xyz, mut labels) = (Vec::with_capacity(10_000_000), Vec::new());
    for car in 0..10_000u32 {
        let (cx, cy) = (
            (car % 100) as f32 * 4.0 - 200.0,
            (car / 100) as f32 * 4.0 - 200.0,
        );
        for p in 0..1000u32 {
            let (i, j, k) = (p % 10, (p / 10) % 10, p / 100);
            xyz.push([
                cx + i as f32 * 0.15,
                cy + j as f32 * 0.15,
                k as f32 * 0.15 - 1.5,
            ]);
        }
        let instance = u16::try_from(car + 1).unwrap();
        labels.extend(std::iter::repeat_n(Label::new(10, instance), 1000));
    }
    let scan = Scan {
        remission: vec![0.3; xyz.len()],
        xyz,
    };
    scan.write(&seq.velodyne(0)).unwrap();
    write_labels(&seq.labels(0), &labels).unwrap();
    drop((scan, labels));

    let out = dir.path().join("graphs");
    let Some((ok, err, mib)) = graphs_with_peak_rss(&data, &out) else {
        return;
    };
    assert!(ok, "{err}");
    let path = out.join("00/000000.json");
    let graph = semgraph::graph_file::read_graph(&path).unwrap();
    eprintln!(
        "10M points: {} nodes, {} edges, peak RSS {mib:.0} MiB",
        graph.nodes.len(),
        graph.edges.len()
    );
    assert_eq!(graph.nodes.len(), 10_000);
    // The scan is 160 MB on disk; reading it holds the bytes and the arrays (32 B a point).
    assert!(mib < 2048.0, "peak RSS {mib:.0} MiB");

    let sgpr = semgraph::shared::shared_dir().join("reference/checkpoints/sgpr_model.pth");
    if !sgpr.is_file() {
        eprintln!("skipping the scoring step: no {}", sgpr.display());
        return;
    }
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
    eprintln!("a pair of 10,000-node graphs scored, peak RSS {mib:.0} MiB");
    assert!(mib < 1024.0, "peak RSS {mib:.0} MiB");
}
