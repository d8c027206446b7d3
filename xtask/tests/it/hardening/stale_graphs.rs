//! Defect 4: `graphs` reused a folder's graphs whatever the flags: graphs built with boxes
//! counted as "already present" for `--fpfh` (0 written, no descriptors), and so for another
//! `--class-map` or another dataset. Now `OUT/NN/semgraph.json` records what the folder was
//! built from and with, and a run with other settings is refused, naming the setting.

use super::{Scratch, args, succeeds};
use crate::common::{write_dataset, xtask_fails};

#[test]
fn graphs_refuses_a_folder_built_with_other_settings() {
    let sc = Scratch::new();
    write_dataset(&sc.path("other"), "00", 3);
    let graphs = |dataset: &str, extra: &[&str]| {
        let mut a = args(&["graphs", "--dataset", dataset, "--sequence", "00"]);
        a.extend(args(&["--out", &sc.at("g"), "--jobs", "1"]));
        a.extend(args(extra));
        a
    };
    succeeds(&graphs(&sc.at("data"), &[]));
    let before = std::fs::read(sc.path("g/00/000001.json")).unwrap();
    let map = semgraph::ClassMap::semantic_kitti()
        .to_json()
        .unwrap()
        .replace("\"car\"", "\"auto\"");
    let map = sc.file("map.json", map);
    for (a, setting) in [
        (graphs(&sc.at("data"), &["--fpfh"]), "graph.descriptor"),
        (
            graphs(&sc.at("data"), &["--class-map", &map]),
            "graph.class_map",
        ),
        (graphs(&sc.at("other"), &[]), "scans"),
        (
            graphs(&sc.at("data"), &["--labels-dir", "predictions"]),
            "labels",
        ),
    ] {
        let (_, err) = xtask_fails(&a);
        for needle in ["semgraph.json", "other settings", setting] {
            assert!(err.contains(needle), "{a:?}: `{needle}` not in:\n{err}");
        }
        assert_eq!(std::fs::read(sc.path("g/00/000001.json")).unwrap(), before);
    }
    // The same settings resume: nothing is built again.
    let out = succeeds(&graphs(&sc.at("data"), &[]));
    let line = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        line.contains("0 graphs written, 3 already present"),
        "{line}"
    );
}

#[test]
fn graphs_refuses_a_dataset_simulated_again_with_another_seed() {
    let sc = Scratch::new();
    let simulate = |seed: &str| {
        let mut a = args(&["simulate", "--sequence", "00", "--trajectory", "generated"]);
        a.extend(args(&[
            "--frames", "0..2", "--lidar", "vlp16", "--seed", seed,
        ]));
        a.extend(args(&["--out", &sc.at("sim")]));
        a
    };
    let graphs = args(&[
        "graphs",
        "--dataset",
        &sc.at("sim"),
        "--sequence",
        "00",
        "--out",
        &sc.at("g"),
    ]);
    succeeds(&simulate("1"));
    succeeds(&graphs);
    std::fs::remove_dir_all(sc.path("sim")).unwrap();
    succeeds(&simulate("2"));
    let (_, err) = xtask_fails(&graphs);
    // The poses (body motion is drawn from the seed) or the simulation settings differ.
    assert!(
        err.contains("semgraph.json") && err.contains("other settings"),
        "{err}"
    );
    assert!(
        err.contains("poses:") || err.contains("simulation:"),
        "{err}"
    );
}
