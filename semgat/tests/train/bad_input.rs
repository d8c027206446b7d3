//! Bad settings, empty sets and mismatched resumes give typed errors and write nothing.

use crate::common::{Train, small_model, small_model_with};
use crate::places::{pairs, places};
use semgat::training::{GraphPairs, Run, TrainingConfig, train};
use semgat::{EncoderConfig, Error, Geometry, ModelConfig};
use std::path::Path;

fn train_into(
    model: &ModelConfig,
    settings: &TrainingConfig,
    set: &GraphPairs,
    out: &Path,
    resume: bool,
) -> semgat::Result<()> {
    let run = Run::new(model, settings, set).in_folder(out, resume);
    train::<Train>(&run, &Default::default(), &mut |_| {}).map(|_| ())
}

#[test]
fn zero_epochs_and_empty_sets_are_errors_before_anything_is_written() {
    let _autodiff = crate::common::autodiff_lock();
    let set = pairs(&places(4, 10, 0), 8, 0);
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let zero = TrainingConfig::new().with_epochs(0);
    match train_into(&small_model(), &zero, &set, &out, false) {
        Err(Error::Setting { setting, .. }) => assert_eq!(setting, "epochs"),
        other => panic!("{other:?}"),
    }
    let one = TrainingConfig::new().with_epochs(1).with_batch_size(0);
    assert!(matches!(
        train_into(&small_model(), &one, &set, &out, false),
        Err(Error::Setting { setting, .. }) if setting == "batch_size"
    ));
    let one = TrainingConfig::new().with_epochs(1);
    match train_into(&small_model(), &one, &GraphPairs::new(), &out, false) {
        Err(e @ Error::NoPairs { .. }) => assert_eq!(e.to_string(), "no training pairs"),
        other => panic!("{other:?}"),
    }
    // An FPFH model on graphs without descriptors.
    let fpfh = ModelConfig::new(
        EncoderConfig::paper()
            .with_node_num(12)
            .with_k(5)
            .with_geometry(Some(Geometry::Fpfh)),
        semgat::ComparatorConfig::paper(),
    );
    match train_into(&fpfh, &one, &set, &out, false) {
        Err(Error::Input(reason)) => assert!(reason.contains("FPFH"), "{reason}"),
        other => panic!("{other:?}"),
    }
    assert!(!out.exists(), "nothing may be written");
}

#[test]
fn a_checkpoint_of_another_model_or_setting_is_not_resumed_nor_overwritten() {
    let _autodiff = crate::common::autodiff_lock();
    let set = pairs(&places(4, 10, 0), 8, 0);
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let settings = TrainingConfig::new().with_epochs(1).with_batch_size(8);
    train_into(&small_model(), &settings, &set, &out, false).unwrap();
    let state = out.join("checkpoint/state.json");
    let before = std::fs::read(&state).unwrap();

    let other = small_model_with(|e| e.with_k(4));
    match train_into(&other, &settings, &set, &out, true) {
        Err(e @ Error::Resume { .. }) => {
            let text = e.to_string();
            assert!(
                text.contains("state.json") && text.contains("model.encoder.k was 5, is 4"),
                "{text}"
            );
        }
        other => panic!("{other:?}"),
    }
    let faster = settings.clone().with_learning_rate(1e-2);
    match train_into(&small_model(), &faster, &set, &out, true) {
        Err(e @ Error::Resume { .. }) => {
            assert!(e.to_string().contains("training.learning_rate"), "{e}")
        }
        other => panic!("{other:?}"),
    }
    let other_data = pairs(&places(4, 10, 9), 8, 0);
    assert!(matches!(
        train_into(&small_model(), &settings, &other_data, &out, true),
        Err(Error::Resume { .. })
    ));
    // Without --resume an existing checkpoint is never overwritten.
    assert!(matches!(
        train_into(&small_model(), &settings, &set, &out, false),
        Err(Error::Resume { .. })
    ));
    assert_eq!(std::fs::read(&state).unwrap(), before);
}
