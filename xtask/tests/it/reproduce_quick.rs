//! A small end-to-end run of the main job: simulate two generated sequences, build graphs and
//! pairs, train the paper's model briefly, evaluate it, write the report; then resume.

use burn::backend::Autodiff;
use semgat::CpuBackend;
use xtask::pipeline::{ReproduceConfig, reproduce};

#[test]
fn quick_reproduction_runs_end_to_end_and_resumes() {
    let dir = tempfile::tempdir().unwrap();
    let mut config = ReproduceConfig::quick(dir.path());
    config.stride = 20;
    config.training.epochs = 2;
    let device = Default::default();
    let report = reproduce::<Autodiff<CpuBackend>>(&config, &device, &|_, _, _| {}).unwrap();

    assert_eq!(report.sequences.len(), 1);
    let test = &report.sequences[0];
    assert!(test.scans > 50, "{test:?}");
    assert!((20.0..=70.0).contains(&test.mean_nodes), "{test:?}");
    assert!(
        test.ours.positives > 0 && test.ours.negatives > 0,
        "{test:?}"
    );
    assert!(test.ours.max_f1 > 0.0 && test.ours.max_f1 <= 1.0);
    assert!(report.training_pairs > 0 && report.final_loss.is_finite());
    for file in [
        "report.json",
        "report.md",
        "pairs/08.txt",
        "pairs/08.txt.counts.json",
    ] {
        assert!(dir.path().join(file).is_file(), "{file}");
    }
    let written: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("report.json")).unwrap())
            .unwrap();
    assert_eq!(
        written["sequences"][0]["ours"]["positives"],
        test.ours.positives
    );

    // A second run finds the scans and graphs and measures the same pairs.
    let again = reproduce::<Autodiff<CpuBackend>>(&config, &device, &|_, _, _| {}).unwrap();
    assert_eq!(again.sequences[0].ours.positives, test.ours.positives);
    assert_eq!(again.sequences[0].scans, test.scans);
    let first_prepare = report.seconds["simulate + graphs + pairs"];
    let second_prepare = again.seconds["simulate + graphs + pairs"];
    assert!(
        second_prepare < first_prepare / 2.0,
        "resume took {second_prepare} s vs {first_prepare} s"
    );
}
