//! KITTI-360 through the command line: `kitti360 simulate` writes a drive in the KITTI-360
//! layout, `kitti360 export` writes it as a SemanticKITTI-layout sequence with recovered
//! labels, and `graphs --class-map kitti360` builds its graphs; a missing drive is refused.

use crate::common::{files_under, path_str, xtask, xtask_fails};
use semgraph::dataset::SequenceDir;
use semgraph::graph_file::read_graph;

#[test]
fn a_simulated_kitti360_drive_exports_to_graphs_of_kitti360_classes() {
    let dir = tempfile::tempdir().unwrap();
    let at = |name: &str| path_str(&dir.path().join(name));
    // A cheap sensor: the HDL-64E at a quarter of its azimuth resolution.
    let lidar = semsim::LidarConfig {
        azimuth_steps: 520,
        ..semsim::LidarConfig::hdl64()
    };
    std::fs::write(dir.path().join("lidar.json"), lidar.to_json().unwrap()).unwrap();
    let simulate = [
        "kitti360",
        "simulate",
        "--root",
        &at("kitti360"),
        "--sequence",
        "03",
        "--trajectory",
        "generated",
        "--frames",
        "0..12",
        "--lidar",
        &at("lidar.json"),
        "--window-frames",
        "6",
    ];
    let out = String::from_utf8(xtask(&simulate).stdout).unwrap();
    assert!(out.contains("12 scans and 2 windows"), "{out}");
    let drive = dir
        .path()
        .join("kitti360/data_3d_raw/2013_05_28_drive_0003_sync");
    assert_eq!(files_under(&drive).len(), 12);

    let export = [
        "kitti360",
        "export",
        "--root",
        &at("kitti360"),
        "--drive",
        "2013_05_28_drive_0003_sync",
        "--out",
        &at("dataset"),
        "--sequence",
        "03",
    ];
    let out = String::from_utf8(xtask(&export).stdout).unwrap();
    assert!(
        out.contains("12 scans written (0 without a pose, 0 without a window)"),
        "{out}"
    );
    let sequence = SequenceDir::new(&dir.path().join("dataset"), "03");
    assert_eq!(sequence.frames().unwrap().len(), 12);

    let graphs = [
        "graphs",
        "--dataset",
        &at("dataset"),
        "--sequence",
        "03",
        "--class-map",
        "kitti360",
        "--out",
        &at("graphs"),
    ];
    xtask(&graphs);
    let files: Vec<_> = files_under(&dir.path().join("graphs/03"))
        .into_iter()
        .filter(|f| f.file_name().is_some_and(|n| n != "semgraph.json"))
        .collect();
    assert_eq!(files.len(), 12, "{files:?}");
    // The generated street has buildings, vegetation and poles on both sides: a graph of
    // KITTI-360's node classes has several nodes and more than one class.
    let graph = read_graph(&files[5]).unwrap();
    let classes: std::collections::BTreeSet<_> = graph.nodes.iter().map(|n| n.class).collect();
    assert!(graph.nodes.len() >= 5 && classes.len() >= 2, "{graph:?}");

    // A drive that is not there is refused, naming what is missing.
    let mut missing = export.map(String::from);
    missing[5] = "2013_05_28_drive_0009_sync".into();
    let (_, stderr) = xtask_fails(&missing);
    assert!(stderr.contains("2013_05_28_drive_0009_sync"), "{stderr}");
}
