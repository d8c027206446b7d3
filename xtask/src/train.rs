//! `cargo xtask train`: train a model of the paper's tables with the published recipe.

use crate::pairs::{GenerationArgs, sequence_pairs};
use crate::progress::bar;
use anyhow::{Context, bail};
use burn::backend::Autodiff;
use indicatif::ProgressBar;
use semeval::PrCurve;
use semgat::training::{
    GraphPairs, Progress, Recipe, Run, Trained, TrainingConfig, Validation, ValidationSet, train,
};
use semgat::{CpuBackend, ModelConfig};
use semgraph::dataset::SequenceDir;
use serde::Serialize;
use std::path::PathBuf;
use std::time::Instant;

/// The backend training runs on.
type TrainBackend = Autodiff<CpuBackend>;

/// The recipes, as flags.
#[derive(Clone, Copy, clap::ValueEnum)]
enum RecipeArg {
    /// The paper's text: learning rate 1e-4, weight decay 1e-2 (PyTorch's default), no dropout.
    Paper,
    /// The released config: learning rate 1e-3, weight decay 5e-4, dropout 0.05.
    Released,
}

/// Flags of `cargo xtask train`.
#[derive(clap::Args)]
pub struct Args {
    /// Dataset root (the folder holding `sequences/`): poses label the pairs.
    #[arg(long)]
    dataset: PathBuf,
    /// Graphs folder (`DIR/NN/NNNNNN.json`, as `cargo xtask graphs` writes).
    #[arg(long)]
    graphs: PathBuf,
    /// `slc` (the paper's model), `sgpr`, or a `ModelConfig` JSON file (an ablation).
    #[arg(long, default_value = "slc")]
    model: String,
    /// Run folder: `checkpoint/`, `best/`, `log.jsonl`, `summary.json`.
    #[arg(long)]
    out: PathBuf,
    /// Continue the run in `--out` from its checkpoint (a fresh start when it has none).
    #[arg(long)]
    resume: bool,
    /// Sequences to train on.
    #[arg(long, value_delimiter = ',', default_value = "01,03,04,09,10")]
    train_sequences: Vec<String>,
    /// Held-out sequence validated after every epoch (the best epoch is kept).
    #[arg(long, default_value = "08")]
    validation_sequence: String,
    /// Folder of published pair lists `DIR/NN.txt` (e.g. `../shared/kitti/pair_lists`),
    /// labelled with the dataset's poses; without it, pairs are generated from the poses.
    #[arg(long)]
    pair_lists: Option<PathBuf>,
    /// Seed of generated pair lists.
    #[arg(long, default_value_t = 0)]
    pairs_seed: u64,
    #[command(flatten)]
    generation: GenerationArgs,
    /// Hyper-parameters: the paper's text or the released config.
    #[arg(long, value_enum, default_value = "paper")]
    recipe: RecipeArg,
    /// Epochs (default: the recipe's 50).
    #[arg(long)]
    epochs: Option<usize>,
    /// Pairs per optimiser step (default: the recipe's 128).
    #[arg(long)]
    batch_size: Option<usize>,
    /// Learning rate (default: the recipe's).
    #[arg(long)]
    learning_rate: Option<f64>,
    /// Nodes per graph (default: the model's, 50 for slc and 100 for sgpr).
    #[arg(long)]
    node_num: Option<usize>,
    /// Seed of every random step of training (initial weights, shuffling, node subsampling,
    /// augmentation, dropout).
    #[arg(long, default_value_t = 0)]
    seed: u64,
}

/// `OUT/summary.json`.
#[derive(Serialize)]
struct Summary<'a> {
    model: &'a str,
    config: serde_json::Value,
    training: &'a TrainingConfig,
    train_sequences: &'a [String],
    validation_sequence: &'a str,
    pair_source: String,
    training_pairs: usize,
    training_positives: usize,
    validation_pairs: usize,
    validation_positives: usize,
    /// Max F1 and AP of a constant score on the validation pairs.
    validation_chance: Validation,
    best_epoch: Option<usize>,
    best_validation: Option<Validation>,
    epochs: usize,
    final_loss: f64,
    /// Mean training pairs per second over the epochs (validation excluded).
    pairs_per_second: f64,
    /// Wall-clock seconds of this invocation.
    seconds: f64,
}

/// Runs the command.
pub fn run(args: Args) -> anyhow::Result<()> {
    let started = Instant::now();
    let recipe = match args.recipe {
        RecipeArg::Paper => Recipe::Paper,
        RecipeArg::Released => Recipe::Released,
    };
    let mut model = recipe.model(&model_config(&args.model)?);
    if let Some(n) = args.node_num {
        model.encoder.node_num = n;
    }
    let mut training = recipe.training().with_seed(args.seed);
    training.epochs = args.epochs.unwrap_or(training.epochs);
    training.batch_size = args.batch_size.unwrap_or(training.batch_size);
    training.learning_rate = args.learning_rate.unwrap_or(training.learning_rate);
    if let Err(e) = training.check() {
        let flag = match &e {
            semgat::Error::Setting { setting, .. } => format!("--{}", setting.replace('_', "-")),
            _ => "training settings".into(),
        };
        return Err(anyhow::Error::new(e).context(flag));
    }

    let (train_set, source) = read_pairs(&args, &args.train_sequences)?;
    if train_set.is_empty() {
        bail!(
            "no training pairs in sequences {} ({source})",
            args.train_sequences.join(", ")
        );
    }
    let validation_sequences = [args.validation_sequence.clone()];
    let (validation_set, _) = read_pairs(&args, &validation_sequences)?;
    if validation_set.is_empty() {
        bail!(
            "no validation pairs in sequence {} ({source})",
            args.validation_sequence
        );
    }
    let metric = |scores: &[f64], labels: &[bool]| validation_metric(scores, labels);
    let run = Run::new(&model, &training, &train_set)
        .with_validation(ValidationSet {
            pairs: &validation_set,
            metric: &metric,
        })
        .in_folder(&args.out, args.resume);
    let mut shown = Shown::default();
    let trained = train::<TrainBackend>(&run, &Default::default(), &mut |p| shown.show(p))
        .with_context(|| format!("training into {}", args.out.display()))?;
    shown.finish();

    let summary = summary(&args, &run, &trained, source, started)?;
    let json = serde_json::to_string_pretty(&summary)?;
    semgraph::write_atomic(&args.out.join("summary.json"), json.as_bytes())?;
    println!(
        "{} epochs on {} pairs; best epoch {} with validation max F1 {:.3} (chance {:.3}) -> {}",
        summary.epochs,
        summary.training_pairs,
        summary.best_epoch.map_or("-".into(), |e| e.to_string()),
        summary.best_validation.map_or(f64::NAN, |v| v.max_f1),
        summary.validation_chance.max_f1,
        args.out.join("best").display()
    );
    Ok(())
}

/// The model named by `--model`.
fn model_config(name: &str) -> anyhow::Result<ModelConfig> {
    Ok(match name {
        "slc" => ModelConfig::paper(),
        "sgpr" => ModelConfig::sgpr(),
        file => {
            let text = std::fs::read_to_string(file)
                .with_context(|| format!("--model {file}: not `slc`, `sgpr` or a readable file"))?;
            serde_json::from_str(&text)
                .with_context(|| format!("--model {file}: not a semgat ModelConfig JSON"))?
        }
    })
}

/// The labelled pairs of `sequences` with their graphs, and where the pairs came from.
fn read_pairs(args: &Args, sequences: &[String]) -> anyhow::Result<(GraphPairs, String)> {
    let mut set = GraphPairs::new();
    let source = match &args.pair_lists {
        Some(dir) => format!("published lists in {}", dir.display()),
        None => "pairs generated from the poses".into(),
    };
    for name in sequences {
        let sequence = SequenceDir::new(&args.dataset, name);
        let labels = sequence.root.join(&sequence.labels_dir);
        if !labels.is_dir() {
            bail!(
                "{}: no such folder: the dataset has no labels for sequence {name}",
                labels.display()
            );
        }
        let list = args
            .pair_lists
            .as_ref()
            .map(|d| d.join(format!("{name}.txt")));
        let generation = (args.generation, args.pairs_seed);
        let (pairs, _, list_name) = sequence_pairs(&sequence, list.as_deref(), generation)
            .with_context(|| format!("pairs of sequence {name}"))?;
        set.add_sequence(&args.graphs, name, &pairs.pairs, &list_name)?;
    }
    Ok((set, source))
}

/// Max F1 and AP of validation scores (semeval's precision-recall curve, ties together).
fn validation_metric(scores: &[f64], labels: &[bool]) -> Validation {
    let curve = PrCurve::new(scores, labels);
    Validation {
        max_f1: curve.max_f1(),
        average_precision: curve.average_precision(),
    }
}

/// The progress bar over a run's steps, with a line per finished epoch.
#[derive(Default)]
struct Shown {
    bar: Option<ProgressBar>,
    last_f1: Option<f64>,
}

impl Shown {
    /// Shows one event.
    fn show(&mut self, progress: &Progress) {
        match *progress {
            Progress::Start {
                first_epoch,
                epochs,
                steps,
            } => {
                let total = (epochs + 1).saturating_sub(first_epoch) * steps;
                self.bar = Some(bar(total, &format!("epoch {first_epoch}/{epochs}")));
            }
            Progress::Step(s) => {
                if let Some(bar) = &self.bar {
                    let f1 = self.last_f1.map_or("-".into(), |f| format!("{f:.3}"));
                    bar.set_message(format!(
                        "epoch {} step {}/{} loss {:.4} {:.0} pairs/s val max F1 {f1}",
                        s.epoch, s.step, s.steps, s.loss, s.pairs_per_second
                    ));
                    bar.inc(1);
                }
            }
            Progress::Epoch { report, best } => {
                self.last_f1 = report.validation.map(|v| v.max_f1);
                let line = format!(
                    "epoch {}: loss {:.4}, validation max F1 {:.3} AP {:.3}, {:.1} pairs/s, {:.0} s{}",
                    report.epoch,
                    report.mean_loss,
                    report.validation.map_or(f64::NAN, |v| v.max_f1),
                    report.validation.map_or(f64::NAN, |v| v.average_precision),
                    report.pairs_per_second,
                    report.seconds,
                    if best.is_some_and(|b| b.epoch == report.epoch) {
                        " (best)"
                    } else {
                        ""
                    }
                );
                match &self.bar {
                    Some(bar) if !bar.is_hidden() => bar.println(line),
                    _ => eprintln!("{line}"),
                }
            }
        }
    }

    /// Clears the bar.
    fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}

/// The summary of a finished run.
fn summary<'a>(
    args: &'a Args,
    run: &Run<'a>,
    trained: &Trained<TrainBackend>,
    pair_source: String,
    started: Instant,
) -> anyhow::Result<Summary<'a>> {
    let validation = run.validation.map(|v| v.pairs).unwrap_or(run.pairs);
    let labels = validation.labels();
    // Each epoch's training time is its pairs over its rate (validation excluded).
    let training_seconds: f64 = trained
        .epochs
        .iter()
        .map(|e| run.pairs.len() as f64 / e.pairs_per_second)
        .sum();
    Ok(Summary {
        model: &args.model,
        config: serde_json::to_value(run.model)?,
        training: run.training,
        train_sequences: &args.train_sequences,
        validation_sequence: &args.validation_sequence,
        pair_source,
        training_pairs: run.pairs.len(),
        training_positives: run.pairs.positives(),
        validation_pairs: validation.len(),
        validation_positives: validation.positives(),
        validation_chance: validation_metric(&vec![0.5; labels.len()], &labels),
        best_epoch: trained.best.map(|b| b.epoch),
        best_validation: trained.best.map(|b| b.validation),
        epochs: trained.epochs.len(),
        final_loss: trained.final_loss(),
        pairs_per_second: (run.pairs.len() * trained.epochs.len()) as f64 / training_seconds,
        seconds: started.elapsed().as_secs_f64(),
    })
}
