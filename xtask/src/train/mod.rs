//! `cargo xtask train`: train a model of the paper's tables with the published recipe.

mod display;
mod summary;

use crate::device_arg::DeviceArg;
use crate::flag_values::sequence_name;
use crate::pairs::{GenerationArgs, sequence_pairs};
use anyhow::{Context, bail};
use display::Shown;
use semgat::ModelConfig;
use semgat::training::{GraphPairs, Recipe, Run, ValidationSet, train_on};
use semgraph::dataset::SequenceDir;
use std::path::PathBuf;
use std::time::Instant;
use summary::Summary;
use xtask::pipeline::validation_metric;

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
    #[arg(long, value_delimiter = ',', default_value = "01,03,04,09,10", value_parser = sequence_name)]
    train_sequences: Vec<String>,
    /// Held-out sequence validated after every epoch (the best epoch is kept).
    #[arg(long, default_value = "08", value_parser = sequence_name)]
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
    #[command(flatten)]
    device: DeviceArg,
}

/// Runs the command.
pub fn run(args: Args) -> anyhow::Result<()> {
    let started = Instant::now();
    let device = args.device.checked()?;
    let recipe = match args.recipe {
        RecipeArg::Paper => Recipe::Paper,
        RecipeArg::Released => Recipe::Released,
    };
    let mut model = recipe.model(&model_config(&args.model)?);
    if let Some(n) = args.node_num {
        model.encoder.node_num = n;
    }
    if let Err(e) = model.check() {
        let flag = match (&e, args.node_num) {
            (semgat::Error::ModelSetting { setting, .. }, Some(_))
                if setting == "encoder.node_num" =>
            {
                "--node-num".to_string()
            }
            _ => format!("--model {}", args.model),
        };
        return Err(anyhow::Error::new(e).context(flag));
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
    // The input is checked: claim the run folder (a second training into it is refused) and
    // remove the temporary files a killed run left there.
    let _lock = semgraph::lock_output(&args.out)?;
    let run = Run::new(&model, &training, &train_set)
        .with_validation(ValidationSet {
            pairs: &validation_set,
            metric: &validation_metric,
        })
        .in_folder(&args.out, args.resume);
    let mut shown = Shown::default();
    let history = train_on(&run, device, &mut |p| shown.show(p))
        .with_context(|| format!("training into {}", args.out.display()))?;
    shown.finish();

    let summary = Summary::of(&args, (&run, &validation_set), &history, source, started)?;
    summary.write(&args.out)?;
    println!("{}", summary.line(&args.out));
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
            semgat::checkpoint::config_from_json_str(file.as_ref(), &text)
                .with_context(|| format!("--model {file}: not a valid semgat ModelConfig JSON"))?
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
