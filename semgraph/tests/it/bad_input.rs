//! Bad files give typed errors that name the file; empty input gives empty output.

use semgraph::{Error, LabelledScan, Scan};
use std::path::Path;

fn write(dir: &Path, name: &str, bytes: &[u8]) -> std::path::PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    path
}

#[test]
fn truncated_bin_is_a_size_error_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let bin = write(dir.path(), "000007.bin", &[0u8; 16 * 3 + 5]);
    let err = Scan::read(&bin).unwrap_err();
    assert!(matches!(err, Error::BinarySize { len: 53, .. }), "{err}");
    assert!(err.to_string().contains("000007.bin"));
}

#[test]
fn a_bin_beyond_the_point_bound_is_refused_by_its_size() {
    use semgraph::scan::MAX_SCAN_POINTS;
    let dir = tempfile::tempdir().unwrap();
    let bin = dir.path().join("000008.bin");
    // Sparse: one point more than the bound, no disk blocks.
    let file = std::fs::File::create(&bin).unwrap();
    file.set_len((MAX_SCAN_POINTS as u64 + 1) * 16).unwrap();
    let err = Scan::read(&bin).unwrap_err();
    assert!(
        matches!(err, Error::ScanTooLarge { points, max, .. }
            if points == MAX_SCAN_POINTS as u64 + 1 && max == MAX_SCAN_POINTS),
        "{err}"
    );
    assert!(err.to_string().contains("000008.bin"), "{err}");
    // At the bound the file is read (its points are zeros here), in chunks.
    file.set_len(MAX_SCAN_POINTS as u64 * 16).unwrap();
    let scan = Scan::read(&bin).unwrap();
    assert_eq!(scan.len(), MAX_SCAN_POINTS);
    assert_eq!(scan.xyz[MAX_SCAN_POINTS - 1], [0.0; 3]);
}

#[test]
fn a_bin_is_read_in_chunks_to_the_same_points_as_its_bytes() {
    let dir = tempfile::tempdir().unwrap();
    // Three and a bit reading chunks of points, all different.
    let n = 3 * (1 << 14) + 5;
    let scan = Scan {
        xyz: (0..n)
            .map(|i| [i as f32, -(i as f32), 0.5 * i as f32])
            .collect(),
        remission: (0..n).map(|i| (i % 7) as f32).collect(),
    };
    let bin = dir.path().join("000009.bin");
    scan.write(&bin).unwrap();
    let read = Scan::read(&bin).unwrap();
    assert_eq!(read, scan);
    assert_eq!(
        Scan::from_bytes(&bin, &std::fs::read(&bin).unwrap()).unwrap(),
        scan
    );
}

#[test]
fn label_count_mismatch_names_the_label_file() {
    let dir = tempfile::tempdir().unwrap();
    let scan = Scan {
        xyz: vec![[1.0, 2.0, 3.0]; 4],
        remission: vec![0.0; 4],
    };
    let bin = dir.path().join("000001.bin");
    scan.write(&bin).unwrap();
    let label = write(dir.path(), "000001.label", &[0u8; 4 * 3]);
    let err = LabelledScan::read(&bin, &label).unwrap_err();
    assert!(
        matches!(
            err,
            Error::LabelCount {
                labels: 3,
                points: 4,
                ..
            }
        ),
        "{err}"
    );
    assert!(err.to_string().contains("000001.label"));
}

#[test]
fn nan_points_in_a_file_are_dropped_with_a_count() {
    let dir = tempfile::tempdir().unwrap();
    let scan = Scan {
        xyz: vec![
            [1.0, 2.0, 3.0],
            [f32::NAN, 0.0, 0.0],
            [0.0, 0.0, f32::NEG_INFINITY],
        ],
        remission: vec![0.0; 3],
    };
    let bin = dir.path().join("a.bin");
    scan.write(&bin).unwrap();
    let labels = vec![semgraph::Label::new(10, 1); 3];
    let label = dir.path().join("a.label");
    semgraph::labels::write_labels(&label, &labels).unwrap();
    let read = LabelledScan::read(&bin, &label).unwrap();
    assert_eq!(
        (read.scan.len(), read.labels.len(), read.dropped_non_finite),
        (1, 1, 2)
    );
}

#[test]
fn empty_files_give_an_empty_graph() {
    let dir = tempfile::tempdir().unwrap();
    let bin = write(dir.path(), "e.bin", &[]);
    let label = write(dir.path(), "e.label", &[]);
    let scan = LabelledScan::read(&bin, &label).unwrap();
    assert!(semgraph::build_graph(&scan, &semgraph::GraphConfig::default(), None).is_empty());
}

#[test]
fn nan_points_set_in_memory_are_left_out_of_the_graph() {
    // A car instance (raw 10, instance 1) and an unlabelled-instance pole cluster (raw 80),
    // built once as they are and once with NaN points among them.
    let mut xyz: Vec<[f32; 3]> = (0..30).map(|i| [i as f32 * 0.1, 0.0, 0.0]).collect();
    xyz.extend((0..120).map(|i| [10.0, 0.0, i as f32 * 0.05]));
    let mut labels = vec![semgraph::Label::new(10, 1); 30];
    labels.extend(vec![semgraph::Label::new(80, 0); 120]);
    let scan = |xyz: Vec<[f32; 3]>, labels: Vec<semgraph::Label>| LabelledScan {
        scan: Scan {
            remission: vec![0.0; xyz.len()],
            xyz,
        },
        labels,
        dropped_non_finite: 0,
    };
    let config = semgraph::GraphConfig::default();
    let clean = semgraph::build_graph(&scan(xyz.clone(), labels.clone()), &config, None);
    assert_eq!(clean.nodes.len(), 2);
    let (mut dirty_xyz, mut dirty_labels) = (xyz, labels);
    for (at, label) in [(3, 10), (40, 80)] {
        dirty_xyz.insert(at, [f32::NAN, 1e30, f32::INFINITY]);
        let instance = if label == 10 { 1 } else { 0 };
        dirty_labels.insert(at, semgraph::Label::new(label, instance));
    }
    let dirty = semgraph::build_graph(&scan(dirty_xyz, dirty_labels), &config, None);
    assert_eq!(dirty, clean);
}

#[test]
fn malformed_graph_json_names_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = write(
        dir.path(),
        "000042.json",
        b"{\"nodes\": [1, 2], \"centers\": [[0, 0]]}",
    );
    let err = semgraph::graph_file::read_graph(&path).unwrap_err();
    assert!(matches!(err, Error::Json { .. }), "{err}");
    assert!(err.to_string().contains("000042.json"), "{err}");
}

#[test]
fn poses_with_the_wrong_column_count_name_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let path = write(
        dir.path(),
        "poses.txt",
        b"1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 0 0 1 0 0 0 0 1\n",
    );
    let err = semgraph::poses::read_poses(&path).unwrap_err();
    assert!(matches!(err, Error::Parse { line: 2, .. }), "{err}");
    assert!(err.to_string().contains("poses.txt:2"), "{err}");
}

#[test]
fn missing_files_are_io_errors_naming_the_file() {
    let err = Scan::read(Path::new("/nonexistent/000000.bin")).unwrap_err();
    assert!(matches!(err, Error::Io { .. }) && err.to_string().contains("/nonexistent/000000.bin"));
}
