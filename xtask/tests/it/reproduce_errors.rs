//! Bad input to a reproduction stops it before anything is written, with an error naming
//! the file or the setting.

use burn::backend::Autodiff;
use semgat::{CpuBackend, ModelKind};
use std::path::{Path, PathBuf};
use xtask::pipeline::{DataSource, ReleasedCheckpoint, ReproduceConfig, Split, reproduce};

/// The error of a reproduction into `out` with `config`, checking that `out` stays empty.
fn refused(config: &ReproduceConfig) -> String {
    let err = reproduce::<Autodiff<CpuBackend>>(config, &Default::default(), &|_, _, _| {})
        .expect_err("bad input must be refused");
    let left: Vec<_> = std::fs::read_dir(&config.out)
        .map(|d| d.filter_map(Result::ok).map(|e| e.path()).collect())
        .unwrap_or_default();
    assert!(left.is_empty(), "partial output {left:?} after: {err:#}");
    format!("{err:#}")
}

/// A real-dataset run on `root` with lists in `lists`, sequences 00 (train), 01
/// (validation), 02 (test).
fn dataset_run(out: &Path, root: &Path, lists: &Path) -> ReproduceConfig {
    let mut config = ReproduceConfig::full(
        out,
        DataSource::Dataset {
            root: root.to_path_buf(),
            pair_lists: Some(lists.to_path_buf()),
        },
    );
    config.split = Split {
        train: vec!["00".into()],
        validation: "01".into(),
        test: vec!["02".into()],
    };
    config
}

/// A temporary folder holding a dataset of sequences 00, 01 and 02 (three scans each), an
/// empty pair-list folder and the output path: `(folder, root, lists, out)`.
fn dataset_of_the_split() -> (tempfile::TempDir, PathBuf, PathBuf, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let (root, lists, out) = (
        dir.path().join("kitti"),
        dir.path().join("lists"),
        dir.path().join("out"),
    );
    for s in ["00", "01", "02"] {
        crate::common::write_dataset(&root, s, 3);
    }
    std::fs::create_dir_all(&lists).unwrap();
    (dir, root, lists, out)
}

#[test]
fn settings_and_an_empty_test_set_are_refused_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let mut config = ReproduceConfig::quick(&out);
    config.budget.training.epochs = 0;
    let err = refused(&config);
    assert!(err.contains("epochs"), "{err}");

    let mut config = ReproduceConfig::quick(&out);
    config.split.test.clear();
    assert!(refused(&config).contains("test set is empty"));
}

#[test]
fn a_dataset_without_labels_or_with_a_list_naming_a_missing_frame_is_refused() {
    let (_dir, root, lists, out) = dataset_of_the_split();
    let list = lists.join("02.txt");
    std::fs::write(&list, "0 1\n1 7\n").unwrap();
    let err = refused(&dataset_run(&out, &root, &lists));
    assert!(
        err.contains(&list.display().to_string()) && err.contains("frame 7"),
        "{err}"
    );

    std::fs::write(&list, "").unwrap();
    let err = refused(&dataset_run(&out, &root, &lists));
    assert!(err.contains("02.txt") && err.contains("empty"), "{err}");

    std::fs::remove_file(&list).unwrap();
    let labels = root.join("sequences/01/labels");
    std::fs::remove_dir_all(&labels).unwrap();
    let err = refused(&dataset_run(&out, &root, &lists));
    assert!(err.contains(&labels.display().to_string()), "{err}");
}

#[test]
fn a_released_checkpoint_of_another_model_is_refused() {
    let Some(sgpr) = semgraph::shared::shared_path_for_test("reference/checkpoints/sgpr_model.pth")
    else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let mut config = ReproduceConfig::quick(dir.path().join("out"));
    config.released = vec![ReleasedCheckpoint {
        kind: ModelKind::Slc,
        path: sgpr.clone(),
    }];
    let err = refused(&config);
    assert!(err.contains(&sgpr.display().to_string()), "{err}");
}

#[test]
fn a_run_into_a_folder_another_run_holds_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let held = semgraph::lock_output(&out).unwrap();
    let err = reproduce::<Autodiff<CpuBackend>>(
        &ReproduceConfig::quick(&out),
        &Default::default(),
        &|_, _, _| {},
    )
    .expect_err("a second run into a held folder");
    let err = format!("{err:#}");
    assert!(
        err.contains("another run is writing into this folder")
            && err.contains(&out.display().to_string()),
        "{err}"
    );
    let left: Vec<_> = crate::common::files_under(&out);
    assert_eq!(left, vec![out.join(semgraph::LOCK_FILE)], "{err}");
    drop(held);
}

#[test]
fn a_dataset_without_a_sequence_of_the_trajectory_tables_is_refused() {
    let (_dir, root, lists, out) = dataset_of_the_split();
    // The split is all there; the odometry table's 05 is not.
    let config = dataset_run(&out, &root, &lists);
    assert!(config.budget.trajectories.sequences.contains(&"05".into()));
    let err = refused(&config);
    let missing = root.join("sequences/05");
    assert!(err.contains(&missing.display().to_string()), "{err}");
}

#[test]
fn a_folder_of_a_run_with_other_settings_is_refused_naming_the_setting() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let first = ReproduceConfig::quick(&out);
    let record = out.join(xtask::pipeline::reproduce::SETTINGS_RECORD);
    semgraph::settings::check_or_record(&record, &first.settings_record()).unwrap();
    let before = std::fs::read(&record).unwrap();
    let mut other = first.clone();
    other.seed = 7;
    let err = reproduce::<Autodiff<CpuBackend>>(&other, &Default::default(), &|_, _, _| {})
        .expect_err("a folder of another seed");
    let err = format!("{err:#}");
    assert!(
        err.contains(&record.display().to_string()) && err.contains("seed: 0 before, 7 now"),
        "{err}"
    );
    assert_eq!(std::fs::read(&record).unwrap(), before);
    let left: Vec<_> = crate::common::files_under(&out)
        .into_iter()
        .filter(|p| !p.ends_with(semgraph::LOCK_FILE))
        .collect();
    assert_eq!(left, vec![record], "{err}");
}

#[test]
fn a_prepared_sequence_simulated_in_another_world_is_refused() {
    // What a run of an earlier simulator leaves: its scans deleted, its graphs marked
    // prepared, and the settings its sequence was simulated with.
    let dir = tempfile::tempdir().unwrap();
    let config = ReproduceConfig::quick(dir.path().join("out"));
    let sequence = config.out.join("dataset/sequences/00");
    std::fs::create_dir_all(&sequence).unwrap();
    std::fs::create_dir_all(config.out.join("graphs")).unwrap();
    std::fs::write(config.out.join("graphs/00.prepared"), "0\n").unwrap();
    let record = sequence.join("semsim.json");
    std::fs::write(&record, r#"{"trajectory": "a drive of another world"}"#).unwrap();
    let err = xtask::pipeline::prepare::prepare_sequence(
        &config,
        "00",
        xtask::pipeline::prepare::Role::Train,
        &|_, _, _| {},
    )
    .expect_err("graphs of another world");
    let err = format!("{err:#}");
    assert!(
        err.contains(&record.display().to_string()) && err.contains("a drive of another world"),
        "{err}"
    );
}
