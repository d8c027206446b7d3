//! Stage 2 of a reproduction run: train every model of the tables through the one
//! published-recipe path (`semgat::training::train`), validated on the held-out sequence,
//! checkpointed into `OUT/models/<name>/run` (a killed run resumes there) and saved as
//! `OUT/models/<name>/model.{mpk,json}` (a model already saved is not trained again).

use super::Progress;
use super::config::ReproduceConfig;
use super::graph_sets::GraphSet;
use super::log::RunLog;
use super::models::{ModelSpec, TrainingPairs, trained_as};
use super::prepare::{PreparedSequence, sequence_dir};
use anyhow::{Context, bail};
use semeval::PrCurve;
use semgat::FusedAutodiffBackend;
use semgat::checkpoint;
use semgat::training::{
    GraphPairs, Progress as TrainingProgress, Run, Validation, ValidationSet, train,
};
use semgraph::pairs::{LabelledPair, PairGeneration, generate_frame_pairs, write_labelled_pairs};
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Instant;

/// The saved model of `name`: `OUT/models/<name>/model` (a checkpoint stem).
pub fn model_stem(config: &ReproduceConfig, name: &str) -> PathBuf {
    config.out.join("models").join(name).join("model")
}

/// Max F1 and AP of validation scores (semeval's precision-recall curve, ties together).
pub fn validation_metric(scores: &[f64], labels: &[bool]) -> Validation {
    let curve = PrCurve::new(scores, labels);
    Validation {
        max_f1: curve.max_f1(),
        average_precision: curve.average_precision(),
    }
}

/// What a saved model was trained with: its configuration, the settings, the split, the
/// pairs' budget and, when not the lists, its pairs (`settings.json` beside the model).
fn training_identity(config: &ReproduceConfig, spec: &ModelSpec) -> String {
    let mut identity = serde_json::json!({
        "model": spec.config.to_string(),
        "graphs": spec.graphs.dir_name(),
        "training": config.budget.training.clone().with_seed(config.seed).to_string(),
        "train": config.split.train,
        "validation": config.split.validation,
        "pairs_per_sequence": config.budget.pairs_per_sequence,
        "stride": config.budget.stride,
    });
    if spec.pairs == TrainingPairs::Revisits {
        identity["pairs"] = "revisits".into();
    }
    identity.to_string()
}

/// The training and validation pairs of one graph set.
struct PairSets {
    training: GraphPairs,
    validation: GraphPairs,
}

/// Trains every model of `specs` that is not saved yet (each configuration once).
///
/// # Errors
/// Training, graph-reading and checkpoint errors naming their file.
pub fn train_models<B: FusedAutodiffBackend>(
    config: &ReproduceConfig,
    specs: &[ModelSpec],
    sequences: &BTreeMap<String, PreparedSequence>,
    device: &B::Device,
    log: &RunLog,
    progress: Progress,
) -> anyhow::Result<()> {
    let mut pair_sets: BTreeMap<(GraphSet, TrainingPairs), PairSets> = BTreeMap::new();
    let to_train: Vec<&ModelSpec> = specs
        .iter()
        .filter(|s| trained_as(specs, s).name == s.name)
        .collect();
    for (k, spec) in to_train.iter().enumerate() {
        let stem = model_stem(config, &spec.name);
        let settings = stem.with_file_name("settings.json");
        let identity = training_identity(config, spec);
        // The settings are written last: without them, or without either model file
        // (killed between the files, or deleted by hand), the model is trained again,
        // resuming from its last epoch, and saved again.
        let (record, model_config) = checkpoint::record_paths(&stem);
        if settings.is_file() && record.is_file() && model_config.is_file() {
            let saved = std::fs::read_to_string(&settings)
                .with_context(|| format!("reading {}", settings.display()))?;
            if saved != identity {
                bail!(
                    "{}: the saved model was trained with other settings; use another --out \
                     or delete {}",
                    settings.display(),
                    stem.with_file_name("").display()
                );
            }
            log.record("train", &spec.name, 0.0, true, serde_json::Value::Null)?;
            continue;
        }
        let sets = match pair_sets.entry((spec.graphs, spec.pairs)) {
            std::collections::btree_map::Entry::Occupied(e) => e.into_mut(),
            std::collections::btree_map::Entry::Vacant(e) => {
                e.insert(pair_sets_of(config, spec.graphs, spec.pairs, sequences)?)
            }
        };
        let sets = &*sets;
        let started = Instant::now();
        let training = config.budget.training.clone().with_seed(config.seed);
        let run_dir = stem.with_file_name("run");
        let run = Run::new(&spec.config, &training, &sets.training)
            .with_validation(ValidationSet {
                pairs: &sets.validation,
                metric: &validation_metric,
            })
            .in_folder(&run_dir, true);
        let stage = format!("train {} ({}/{})", spec.name, k + 1, to_train.len());
        let trained = train::<B>(&run, device, &mut |p| {
            if let TrainingProgress::Epoch { report, .. } = p {
                progress(&stage, report.epoch, training.epochs);
            }
        })
        .with_context(|| format!("training {} into {}", spec.name, run_dir.display()))?;
        checkpoint::save(&trained.best_model, &spec.config, &stem)?;
        semgraph::write_atomic(&settings, identity.as_bytes())?;
        log.record(
            "train",
            &spec.name,
            started.elapsed().as_secs_f64(),
            false,
            serde_json::json!({
                "training_pairs": sets.training.len(),
                "validation_pairs": sets.validation.len(),
                "epochs": trained.history.epochs,
                "best": trained.history.best,
            }),
        )?;
    }
    Ok(())
}

/// The training pairs of the training sequences (at most the budget's number per sequence)
/// and the validation sequence's pairs, of the kind `kind`, with their graphs of `set`.
fn pair_sets_of(
    config: &ReproduceConfig,
    set: GraphSet,
    kind: TrainingPairs,
    sequences: &BTreeMap<String, PreparedSequence>,
) -> anyhow::Result<PairSets> {
    let graphs = set.dir(&config.out.join("graphs"));
    let add = |pairs: &mut GraphPairs, name: &str, limit: Option<usize>| {
        let s = sequences
            .get(name)
            .with_context(|| format!("sequence {name} was not prepared"))?;
        let (listed, source) = match kind {
            TrainingPairs::Lists => (s.pairs.pairs.clone(), s.source.clone()),
            TrainingPairs::Revisits => revisit_pairs(config, s)?,
        };
        let kept = subsample(&listed, limit, config.seed);
        pairs
            .add_sequence(&graphs, name, &kept, &source)
            .with_context(|| format!("the {} graphs of sequence {name}", set.dir_name()))
    };
    let mut training = GraphPairs::new();
    for name in &config.split.train {
        add(&mut training, name, config.budget.pairs_per_sequence)?;
    }
    let mut validation = GraphPairs::new();
    add(&mut validation, &config.split.validation, None)?;
    Ok(PairSets {
        training,
        validation,
    })
}

/// The true revisits of a prepared sequence's frames (more than 50 frames apart, within
/// 3 m) and as many non-revisits, drawn with the run's seed; written to
/// `OUT/pairs/revisits/NN.txt`. Returns them and their name.
///
/// # Errors
/// The poses' reader's errors; a frame without a pose.
pub(super) fn revisit_pairs(
    config: &ReproduceConfig,
    sequence: &PreparedSequence,
) -> anyhow::Result<(Vec<LabelledPair>, String)> {
    let name = &sequence.name;
    let source = format!("sequence {name} (true revisits)");
    let poses = sequence_dir(config, name).camera_poses()?;
    let generation = PairGeneration::revisits(config.seed);
    let set = generate_frame_pairs(&source, &poses, &sequence.frames, &generation)?;
    let path = config
        .out
        .join("pairs")
        .join("revisits")
        .join(format!("{name}.txt"));
    if !path.is_file() {
        let counts = set.counts(generation.thresholds, Some(config.seed));
        write_labelled_pairs(&path, &set, &counts)?;
    }
    Ok((set.pairs, source))
}

/// At most `limit` of `pairs`, drawn with `seed` (in list order).
fn subsample(pairs: &[LabelledPair], limit: Option<usize>, seed: u64) -> Vec<LabelledPair> {
    let Some(limit) = limit.filter(|&l| l < pairs.len()) else {
        return pairs.to_vec();
    };
    let mut keyed: Vec<(u64, usize)> = pairs
        .iter()
        .enumerate()
        .map(|(k, p)| (semeval::frame_seed(seed ^ p.i as u64, p.j), k))
        .collect();
    keyed.sort_unstable();
    let mut kept: Vec<usize> = keyed.iter().take(limit).map(|&(_, k)| k).collect();
    kept.sort_unstable();
    kept.into_iter().map(|k| pairs[k]).collect()
}
