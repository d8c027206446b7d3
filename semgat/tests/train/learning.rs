//! A short training on synthetic places learns to tell revisits from other places: on
//! held-out places its validation max F1 is clearly above the chance level of the
//! validation set (every pair predicted a revisit) and above the untrained model's.

use crate::common::{Train, metric, small_model};
use crate::places::{chance_max_f1, max_f1, pairs, places};
use burn::module::AutodiffModule;
use semgat::training::{Progress, Run, TrainingConfig, ValidationSet, train, validation_scores};

#[test]
fn training_beats_chance_on_held_out_places() {
    let _autodiff = crate::common::autodiff_lock();
    let training_places = places(40, 20, 10);
    let held_out = places(20, 20, 11);
    let training_pairs = pairs(&training_places, 320, 12);
    let validation_pairs = pairs(&held_out, 200, 13);
    let model = small_model();
    let settings = TrainingConfig::new()
        .with_epochs(8)
        .with_batch_size(32)
        .with_learning_rate(3e-3)
        .with_seed(1);
    let validation = ValidationSet {
        pairs: &validation_pairs,
        metric: &metric,
    };
    let device = Default::default();
    let mut per_epoch = Vec::new();
    let trained = train::<Train>(
        &Run::new(&model, &settings, &training_pairs).with_validation(validation),
        &device,
        &mut |p| {
            if let Progress::Epoch { report, .. } = p {
                per_epoch.push((report.mean_loss, report.validation.map(|v| v.max_f1)));
            }
        },
    )
    .unwrap();
    let labels = validation_pairs.labels();
    let chance = chance_max_f1(&labels);
    let untrained_model = small_model().init::<Train>(&device).valid();
    let untrained = max_f1(
        &validation_scores(&untrained_model, &model, &validation_pairs, 1, &device).unwrap(),
        &labels,
    );
    let best = trained.history.best.expect("validated every epoch");
    eprintln!(
        "held-out max F1 {:.3} (epoch {}), chance {chance:.3}, untrained {untrained:.3}; \
         per epoch (loss, max F1): {per_epoch:.3?}",
        best.validation.max_f1, best.epoch
    );
    assert!(
        best.validation.max_f1 > chance + 0.15,
        "max F1 {} vs chance {chance}",
        best.validation.max_f1
    );
    assert!(
        best.validation.max_f1 > untrained + 0.1,
        "untrained {untrained}"
    );
    let (first_loss, last_loss) = (per_epoch[0].0, trained.history.final_loss());
    assert!(last_loss < first_loss, "loss {first_loss} -> {last_loss}");
}
