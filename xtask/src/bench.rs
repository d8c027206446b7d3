//! `cargo xtask bench`: the performance figures of the project on this machine.
//!
//! Each figure is measured in a child process (`xtask bench-row`, hidden): the one-core rows
//! get one rayon thread and one matmul thread, and the memory row gets a process of its own
//! whose peak resident set is the figure. The workloads are fixed and seeded
//! ([`rows`]); each is run once untimed, then timed a few times, and the median is kept.
//! With `--device wgpu`, the rows that run a network (training, encoding) are measured on
//! wgpu, and only they.

mod rows;

use crate::device_arg::DeviceArg;
use crate::progress::bar;
use anyhow::{Context, bail};
use semgat::Device;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use std::process::Command;

/// Flags of `cargo xtask bench`.
#[derive(clap::Args)]
pub struct Args {
    /// Also write the figures as JSON (atomically).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Tiny workloads that finish in seconds (to check the command); the figures are not
    /// comparable with the targets.
    #[arg(long)]
    quick: bool,
    /// Where the training and encoding rows run.
    #[command(flatten)]
    device: DeviceArg,
}

/// Flags of the hidden `cargo xtask bench-row`, run by `bench` in a child process.
#[derive(clap::Args)]
pub struct RowArgs {
    /// The figure to measure.
    #[arg(long, value_enum)]
    row: Row,
    /// Tiny workloads.
    #[arg(long)]
    quick: bool,
    #[command(flatten)]
    device: DeviceArg,
}

/// The figures, one workload each.
#[derive(Clone, Copy, Debug, PartialEq, clap::ValueEnum)]
pub enum Row {
    /// Training pairs per second, all cores, batch 128.
    Train,
    /// Graphs encoded per second, one core, batch 64, 50 nodes.
    Encode,
    /// Cached comparisons per second, one core, one query against 65,536 vectors.
    Compare,
    /// Milliseconds per `build_graph` of a 120k-point scan, one core.
    GraphBuild,
    /// HDL-64E scans simulated per second, one core.
    Simulate,
    /// Peak resident memory while training with 36k pairs in memory.
    TrainMemory,
    /// Milliseconds of one VSG query against 4,500 stored scans, verification included,
    /// one core.
    RetrievalQuery,
}

/// What a row measures and what the project aims for.
struct Spec {
    row: Row,
    key: &'static str,
    figure: &'static str,
    unit: &'static str,
    one_thread: bool,
    /// Whether the row runs a network, on the device of `--device`.
    on_device: bool,
    /// The acceptance target and the aim; higher is better unless `lower_is_better`.
    target: f64,
    aim: Option<f64>,
    lower_is_better: bool,
}

const SPECS: [Spec; 7] = [
    Spec {
        row: Row::Train,
        key: "train_pairs_per_s",
        figure: "training, batch 128, AdamW step included",
        unit: "pairs/s",
        one_thread: false,
        on_device: true,
        target: 500.0,
        aim: Some(1_000.0),
        lower_is_better: false,
    },
    Spec {
        row: Row::Encode,
        key: "encode_graphs_per_s",
        figure: "encoding, batch 64, 50 nodes",
        unit: "graphs/s",
        one_thread: true,
        on_device: true,
        target: 2_000.0,
        aim: Some(4_000.0),
        lower_is_better: false,
    },
    Spec {
        row: Row::Compare,
        key: "compare_per_s",
        figure: "cached comparisons, 1 query vs 65,536",
        unit: "pairs/s",
        one_thread: true,
        on_device: false,
        target: 10e6,
        aim: Some(20e6),
        lower_is_better: false,
    },
    Spec {
        row: Row::GraphBuild,
        key: "graph_build_ms",
        figure: "build_graph, 120k-point labelled scan",
        unit: "ms",
        one_thread: true,
        on_device: false,
        target: 10.0,
        aim: Some(5.0),
        lower_is_better: true,
    },
    Spec {
        row: Row::Simulate,
        key: "sim_scans_per_s",
        figure: "HDL-64E scans simulated",
        unit: "scans/s",
        one_thread: true,
        on_device: false,
        target: 15.0,
        aim: Some(25.0),
        lower_is_better: false,
    },
    Spec {
        row: Row::RetrievalQuery,
        key: "retrieval_query_ms",
        figure: "VSG query vs 4,500 stored, 25 verified",
        unit: "ms",
        one_thread: true,
        on_device: false,
        target: 10.0,
        aim: Some(5.0),
        lower_is_better: true,
    },
    Spec {
        row: Row::TrainMemory,
        key: "train_peak_rss_bytes",
        figure: "peak memory, training with 36k pairs",
        unit: "bytes",
        one_thread: false,
        on_device: false,
        target: 2e9,
        aim: None,
        lower_is_better: true,
    },
];

/// What a child reports on its standard output.
#[derive(Debug, Serialize, Deserialize)]
struct Measured {
    value: f64,
    threads: usize,
}

/// One row of the report.
#[derive(Debug, Serialize)]
struct Figure {
    key: &'static str,
    figure: &'static str,
    unit: &'static str,
    threads: usize,
    value: f64,
    target: f64,
    aim: Option<f64>,
    lower_is_better: bool,
    meets_target: bool,
}

/// Runs the command.
pub fn run(args: Args) -> anyhow::Result<()> {
    let device = args.device.checked()?;
    let exe = std::env::current_exe().context("locating the xtask binary")?;
    let specs: Vec<&Spec> = SPECS
        .iter()
        .filter(|s| device == Device::Cpu || s.on_device)
        .collect();
    let progress = bar(specs.len(), "bench");
    let mut figures = Vec::with_capacity(specs.len());
    for spec in specs {
        progress.set_message(spec.key);
        let measured = measure_in_child(&exe, spec, args.quick, device)
            .with_context(|| format!("measuring {}", spec.key))?;
        let meets_target = if spec.lower_is_better {
            measured.value <= spec.target
        } else {
            measured.value >= spec.target
        };
        figures.push(Figure {
            key: spec.key,
            figure: spec.figure,
            unit: spec.unit,
            threads: measured.threads,
            value: measured.value,
            target: spec.target,
            aim: spec.aim,
            lower_is_better: spec.lower_is_better,
            meets_target,
        });
        progress.inc(1);
    }
    progress.finish_and_clear();
    let machine = Machine::this(device)?;
    print_table(&figures, &machine, args.quick);
    if let Some(out) = &args.out {
        let json = report_json(&figures, &machine, args.quick)?;
        let text = serde_json::to_string_pretty(&json)?;
        semgraph::write_atomic(out, text.as_bytes())
            .with_context(|| format!("writing {}", out.display()))?;
        eprintln!("wrote {}", out.display());
    }
    Ok(())
}

/// Runs the hidden `bench-row`: measures one figure and prints it as JSON.
pub fn run_row(args: RowArgs) -> anyhow::Result<()> {
    let value = rows::measure(args.row, args.quick, args.device.device)?;
    let measured = Measured {
        value,
        threads: rayon::current_num_threads(),
    };
    println!("{}", serde_json::to_string(&measured)?);
    Ok(())
}

fn measure_in_child(
    exe: &std::path::Path,
    spec: &Spec,
    quick: bool,
    device: Device,
) -> anyhow::Result<Measured> {
    let mut command = Command::new(exe);
    let name = clap::ValueEnum::to_possible_value(&spec.row)
        .map(|v| v.get_name().to_string())
        .context("row name")?;
    command.args(["bench-row", "--row", &name, "--device", device.name()]);
    if quick {
        command.arg("--quick");
    }
    if spec.one_thread {
        // rayon's pool and matrixmultiply's (used by burn-ndarray) both read these at start.
        command.env("RAYON_NUM_THREADS", "1");
        command.env("MATMUL_NUM_THREADS", "1");
    }
    let out = command.output().context("running the child")?;
    if !out.status.success() {
        bail!(
            "`xtask bench-row --row {name}` failed ({}):\n{}",
            out.status,
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let line = text.lines().last().unwrap_or("");
    serde_json::from_str(line).with_context(|| format!("child printed `{line}`"))
}

/// Threads and CPU of this machine, and the device of the network rows.
struct Machine {
    threads: usize,
    cpu_model: String,
    device: String,
}

impl Machine {
    fn this(device: Device) -> anyhow::Result<Machine> {
        let cpu_model = std::fs::read_to_string("/proc/cpuinfo")
            .ok()
            .and_then(|info| {
                info.lines()
                    .find(|l| l.starts_with("model name"))
                    .and_then(|l| l.split_once(':'))
                    .map(|(_, name)| name.trim().to_string())
            })
            .unwrap_or_else(|| "unknown (no model name in /proc/cpuinfo)".into());
        Ok(Machine {
            threads: std::thread::available_parallelism().map_or(1, usize::from),
            cpu_model,
            device: device.describe()?,
        })
    }
}

/// The JSON report: one key per figure, the machine, and the rows with their targets.
fn report_json(
    figures: &[Figure],
    machine: &Machine,
    quick: bool,
) -> anyhow::Result<serde_json::Value> {
    let mut json = serde_json::Map::new();
    for f in figures {
        json.insert(f.key.into(), f.value.into());
    }
    json.insert("threads".into(), machine.threads.into());
    json.insert("cpu_model".into(), machine.cpu_model.clone().into());
    json.insert("device".into(), machine.device.clone().into());
    json.insert("quick".into(), quick.into());
    json.insert("optimised".into(), (!cfg!(debug_assertions)).into());
    json.insert("rows".into(), serde_json::to_value(figures)?);
    Ok(json.into())
}

/// `12,345.6`-style numbers: thousands separated, 3 significant digits below 100.
fn human(x: f64) -> String {
    if x >= 100.0 {
        let digits = format!("{:.0}", x);
        let mut out = String::new();
        for (i, c) in digits.chars().enumerate() {
            if i > 0 && (digits.len() - i) % 3 == 0 {
                out.push(',');
            }
            out.push(c);
        }
        out
    } else {
        format!("{x:.3}")
            .trim_end_matches('0')
            .trim_end_matches('.')
            .into()
    }
}

fn print_table(figures: &[Figure], machine: &Machine, quick: bool) {
    println!(
        "semloop bench on {} ({} threads), networks on {}{}",
        machine.cpu_model,
        machine.threads,
        machine.device,
        if quick {
            ", QUICK workloads: not comparable with the targets"
        } else {
            ""
        }
    );
    println!(
        "| {:<42} | {:>7} | {:>14} | {:>14} | {:>14} | {:<8} | {:<4} |",
        "figure", "threads", "measured", "target", "aim", "unit", "met"
    );
    println!(
        "| {:-<42} | {:->7} | {:->14} | {:->14} | {:->14} | {:-<8} | {:-<4} |",
        "", "", "", "", "", "", ""
    );
    for f in figures {
        let sign = if f.lower_is_better { "<= " } else { ">= " };
        let scale = |x: f64| if f.unit == "bytes" { x / 1e9 } else { x };
        let unit = if f.unit == "bytes" { "GB" } else { f.unit };
        println!(
            "| {:<42} | {:>7} | {:>14} | {:>14} | {:>14} | {:<8} | {:<4} |",
            f.figure,
            f.threads,
            human(scale(f.value)),
            format!("{sign}{}", human(scale(f.target))),
            f.aim.map(|a| human(scale(a))).unwrap_or_default(),
            unit,
            match (quick, f.meets_target) {
                (true, _) => "-",
                (false, true) => "yes",
                (false, false) => "no",
            }
        );
    }
}
