//! A reproduction on a dataset on disk (`--dataset`): its scans are read rather than
//! simulated, a sequence's published pair list is scored where there is one, and nothing of
//! the dataset is deleted.

use burn::backend::Autodiff;
use semgat::CpuBackend;
use semgraph::dataset::SequenceDir;
use semgraph::pairs::{PairGeneration, generate_frame_pairs};
use semsim::{Trajectory, TrajectorySource, simulate_sequence};
use xtask::pipeline::prepare::{Role, simulation_options};
use xtask::pipeline::{Budget, DataSource, ReproduceConfig, Split, TrajectoryBudget, reproduce};

#[test]
fn a_dataset_run_scores_the_published_list_and_keeps_the_scans() {
    let dir = tempfile::tempdir().unwrap();
    // A user's dataset: three generated worlds simulated to disk, every 40th frame, with
    // predicted labels on the test sequence.
    let mut simulated = ReproduceConfig::quick(dir.path().join("sim"));
    simulated.budget.stride = 40;
    for (name, role) in [("01", Role::Train), ("11", Role::Train), ("08", Role::Test)] {
        let trajectory = Trajectory::load(&TrajectorySource::Generated, name).unwrap();
        let options = simulation_options(&simulated, name, role);
        simulate_sequence(&trajectory, &options, &|_| {}).unwrap();
    }
    let root = dir.path().join("sim/dataset");

    // The published list of 08: every other pair of what the protocol generates, so that a
    // run that generated its own pairs instead would score twice as many.
    let test = SequenceDir::new(&root, "08");
    let frames = test.frames().unwrap();
    let poses = test.camera_poses().unwrap();
    let generated =
        generate_frame_pairs("08", &poses, &frames, &PairGeneration::default()).unwrap();
    let listed: Vec<_> = generated.pairs.iter().step_by(2).collect();
    assert!(listed.iter().any(|p| p.positive) && listed.iter().any(|p| !p.positive));
    let lists = dir.path().join("lists");
    std::fs::create_dir_all(&lists).unwrap();
    let text: String = listed
        .iter()
        .map(|p| format!("{} {}\n", p.i, p.j))
        .collect();
    std::fs::write(lists.join("08.txt"), text).unwrap();

    let mut config = ReproduceConfig::full(
        dir.path().join("out"),
        DataSource::Dataset {
            root: root.clone(),
            pair_lists: Some(lists),
        },
    );
    config.split = Split {
        train: vec!["01".into()],
        validation: "11".into(),
        test: vec!["08".into()],
    };
    config.budget = Budget {
        node_counts: Vec::new(),
        sweeps: false,
        // Every 40th frame on disk: nothing to drive odometry on.
        trajectories: TrajectoryBudget::none(),
        ..Budget::quick()
    };
    config.budget.training.epochs = 2;
    let run =
        reproduce::<Autodiff<CpuBackend>>(&config, &Default::default(), &|_, _, _| {}).unwrap();

    let scored = std::fs::read_to_string(config.out.join("scores/ours/08.csv")).unwrap();
    assert_eq!(
        scored.lines().count(),
        listed.len() + 1,
        "header + the listed pairs"
    );
    for key in [
        "max_f1.ours.08",
        "max_f1.sc.08",
        "max_f1.ours-rn.08",
        "chance.08",
    ] {
        assert!(run.results.get(key).is_some_and(|v| v.is_finite()), "{key}");
    }
    for name in ["01", "11", "08"] {
        let seq = SequenceDir::new(&root, name);
        assert!(!seq.frames().unwrap().is_empty(), "{name}: scans deleted");
    }
    assert_eq!(test.frames().unwrap(), frames);
    assert!(!config.out.join("dataset").exists(), "nothing simulated");
}
