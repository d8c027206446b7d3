//! Defect 8: `simulate --sequence` could write outside `--out`: `/abs/path` and `../../x`
//! escaped it (`OUT/sequences/NAME` joined), and `""` wrote into `OUT/sequences` itself.
//! Now a sequence name is one folder of letters, digits, `_` and `-`
//! (`semgraph::dataset::check_sequence_name`), refused at parse time naming the flag, and by
//! the libraries that write under it.

use super::{Scratch, args, flag_refused};

#[test]
fn simulate_refuses_a_sequence_name_that_is_not_one_folder() {
    let sc = Scratch::new();
    let out = sc.path("work/sim");
    let escape = sc.path("escaped");
    for name in [
        super::s(&escape),
        "../../escaped".to_string(),
        String::new(),
    ] {
        let mut a = args(&["simulate", "--sequence", &name, "--out", &super::s(&out)]);
        a.extend(args(&[
            "--trajectory",
            "generated",
            "--frames",
            "0..1",
            "--lidar",
            "vlp16",
        ]));
        flag_refused(&a, "--sequence", &out);
        for written in [escape.clone(), sc.path("work/escaped"), out.clone()] {
            assert!(!written.exists(), "{name:?} wrote {}", written.display());
        }
    }
}

#[test]
fn the_libraries_refuse_it_too() {
    let dir = tempfile::tempdir().unwrap();
    let options = semsim::SequenceOptions {
        frames: Some(0..1),
        lidar: semsim::LidarConfig::vlp16(),
        ..semsim::SequenceOptions::new(dir.path().join("sim"), "../x")
    };
    let trajectory = semsim::Trajectory::generated("00");
    let err = semsim::simulate_sequence(&trajectory, &options, &|_| {}).unwrap_err();
    assert!(err.to_string().contains("sequence `../x`"), "{err}");
    assert!(!dir.path().join("sim/x").exists());
    let sequence = semgraph::dataset::SequenceDir::new(dir.path(), "00");
    let err = semgraph::batch::build_sequence_graphs(
        &sequence,
        "/abs",
        &dir.path().join("g"),
        &semgraph::GraphConfig::default(),
        1,
        &|_| {},
    )
    .unwrap_err();
    assert!(err.to_string().contains("sequence `/abs`"), "{err}");
}
