//! A run stopped after some epochs and resumed ends with the weights, history and best model
//! of an uninterrupted run with the same seed, bit for bit.

use crate::common::{Train, metric, small_model_with, weights};
use crate::places::{pairs, places};
use semgat::training::{Progress, Run, TrainingConfig, ValidationSet, train};

#[test]
fn a_resumed_run_ends_with_the_weights_of_an_uninterrupted_one() {
    let _autodiff = crate::common::autodiff_lock();
    let world = places(12, 20, 1);
    let (training_pairs, validation_pairs) = (pairs(&world, 48, 2), pairs(&world, 24, 3));
    let model = small_model_with(|e| e.with_dropout(0.05));
    let settings = TrainingConfig::new()
        .with_epochs(3)
        .with_batch_size(16)
        .with_learning_rate(1e-3)
        .with_seed(5);
    let validation = ValidationSet {
        pairs: &validation_pairs,
        metric: &metric,
    };
    let dir = tempfile::tempdir().unwrap();
    let device = Default::default();
    let run = |settings: &TrainingConfig, folder: &str, resume: bool| {
        let mut first_epoch = 0;
        let trained = train::<Train>(
            &Run::new(&model, settings, &training_pairs)
                .with_validation(validation)
                .in_folder(dir.path().join(folder), resume),
            &device,
            &mut |p| {
                if let Progress::Start { first_epoch: e, .. } = p {
                    first_epoch = *e;
                }
            },
        )
        .unwrap();
        (trained, first_epoch)
    };

    let (whole, _) = run(&settings, "whole", false);
    let (_, started) = run(&settings.clone().with_epochs(1), "split", false);
    let (resumed, restarted) = run(&settings, "split", true);
    assert_eq!(
        (started, restarted),
        (1, 2),
        "the resumed call starts at epoch 2"
    );

    assert_eq!(weights(&whole.model), weights(&resumed.model));
    assert_eq!(weights(&whole.best_model), weights(&resumed.best_model));
    assert_eq!(whole.history.best, resumed.history.best);
    let losses = |t: &semgat::training::Trained<Train>| -> Vec<(f64, Option<f64>)> {
        let e = t.history.epochs.iter();
        e.map(|e| (e.mean_loss, e.validation.map(|v| v.max_f1)))
            .collect()
    };
    assert_eq!(losses(&whole), losses(&resumed));
    let log = std::fs::read_to_string(dir.path().join("split/log.jsonl")).unwrap();
    assert_eq!(log.lines().count(), 3, "{log}");

    // The comparison can fail: another seed ends elsewhere.
    let (other, _) = run(&settings.clone().with_seed(6), "other", false);
    assert_ne!(weights(&whole.model), weights(&other.model));
    // Resuming a finished run trains nothing and returns its weights.
    let (again, first) = run(&settings, "whole", true);
    assert_eq!(first, 4);
    assert_eq!(weights(&again.model), weights(&whole.model));
}
