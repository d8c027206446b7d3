//! `cargo xtask train` as a user runs it on a small dataset: it trains, logs and resumes to the
//! weights of an uninterrupted run; bad input fails naming the file or flag and writes nothing.

use crate::common::{write_dataset, xtask};
use semgat::{ComparatorConfig, CpuBackend, EncoderConfig, ModelConfig, checkpoint};
use std::path::{Path, PathBuf};
use std::process::Command;

/// A dataset of sequences 00 and 01 (6 frames each), their graphs, and a small model JSON.
pub(crate) struct Fixture {
    _dir: tempfile::TempDir,
    pub(crate) root: PathBuf,
}

impl Fixture {
    pub(crate) fn new() -> Fixture {
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path().to_path_buf();
        for sequence in ["00", "01"] {
            write_dataset(&root.join("data"), sequence, 6);
            xtask(&[
                "graphs",
                "--dataset",
                path(&root.join("data")),
                "--sequence",
                sequence,
                "--out",
                path(&root.join("graphs")),
            ]);
        }
        let model = ModelConfig::new(
            EncoderConfig::paper()
                .with_node_num(4)
                .with_k(2)
                .with_hidden(vec![8])
                .with_vector_size(8),
            ComparatorConfig::paper().with_vector_size(8),
        );
        std::fs::write(root.join("small.json"), model.to_string()).unwrap();
        Fixture { _dir: dir, root }
    }

    /// `train` on this fixture into `out` with `extra` flags.
    pub(crate) fn args(&self, out: &str, extra: &[&str]) -> Vec<String> {
        let mut args: Vec<String> = [
            "train",
            "--dataset",
            path(&self.root.join("data")),
            "--graphs",
            path(&self.root.join("graphs")),
            "--model",
            path(&self.root.join("small.json")),
            "--out",
            path(&self.root.join(out)),
            "--train-sequences",
            "00",
            "--validation-sequence",
            "01",
            "--batch-size",
            "4",
            "--learning-rate",
            "1e-3",
        ]
        .map(String::from)
        .to_vec();
        args.extend(extra.iter().map(|s| s.to_string()));
        args
    }

    pub(crate) fn train(&self, out: &str, extra: &[&str]) -> String {
        let args = self.args(out, extra);
        let refs: Vec<&str> = args.iter().map(String::as_str).collect();
        String::from_utf8(xtask(&refs).stdout).unwrap()
    }

    /// Runs `train` expecting a failure; returns its stderr.
    fn fails(&self, out: &str, extra: &[&str]) -> String {
        let output = Command::new(env!("CARGO_BIN_EXE_xtask"))
            .args(self.args(out, extra))
            .output()
            .unwrap();
        assert!(!output.status.success(), "{extra:?} succeeded");
        String::from_utf8_lossy(&output.stderr).into_owned()
    }
}

fn path(p: &Path) -> &str {
    p.to_str().expect("temp paths are UTF-8")
}

/// The best model of a run, as bits.
pub(crate) fn best_weights(run: &Path) -> Vec<Vec<u32>> {
    let (model, _) = checkpoint::load::<CpuBackend>(&run.join("best/model"), &Default::default())
        .expect("best model");
    let values = checkpoint::tensor_values(&model).unwrap();
    values
        .iter()
        .map(|t| t.iter().map(|v| v.to_bits()).collect())
        .collect()
}

#[test]
fn train_logs_and_resumes_to_the_uninterrupted_weights() {
    let f = Fixture::new();
    let out = f.train("whole", &["--epochs", "2"]);
    assert!(
        out.contains("2 epochs on") && out.contains("chance 0.667"),
        "{out}"
    );
    f.train("split", &["--epochs", "1"]);
    f.train("split", &["--epochs", "2", "--resume"]);
    let (whole, split) = (f.root.join("whole"), f.root.join("split"));
    let log = |run: &Path| std::fs::read_to_string(run.join("log.jsonl")).unwrap();
    let values = |run: &Path| -> Vec<(f64, f64)> {
        let text = log(run);
        text.lines()
            .map(|l| {
                let v: serde_json::Value = serde_json::from_str(l).unwrap();
                (
                    v["mean_loss"].as_f64().unwrap(),
                    v["validation"]["max_f1"].as_f64().unwrap(),
                )
            })
            .collect()
    };
    assert_eq!(values(&whole).len(), 2);
    assert_eq!(values(&whole), values(&split));
    assert_eq!(best_weights(&whole), best_weights(&split));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(split.join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary["epochs"], 2);
    assert_eq!(summary["training_pairs"].as_u64(), Some(12)); // 6 self pairs, 6 negatives
    assert!(split.join("checkpoint/state.json").is_file());
}

#[test]
fn bad_input_names_the_file_or_flag_and_writes_nothing() {
    let f = Fixture::new();
    let mut case = 0;
    let mut fails = |extra: &[&str], expected: &[&str]| {
        case += 1;
        let out = format!("bad{case}");
        let err = f.fails(&out, extra);
        for e in expected {
            assert!(err.contains(e), "{extra:?}: `{e}` not in {err}");
        }
        assert!(!f.root.join(&out).exists(), "{extra:?} wrote output");
    };
    fails(&["--epochs", "0"], &["--epochs", "epochs` is 0"]);
    fails(&["--batch-size", "0"], &["--batch-size"]);

    // A published list naming a frame without a pose, and an empty list.
    let lists = f.root.join("lists");
    std::fs::create_dir_all(&lists).unwrap();
    std::fs::write(lists.join("00.txt"), "0 0\n0 9\n").unwrap();
    std::fs::write(lists.join("01.txt"), "").unwrap();
    let lists_flag = ["--pair-lists", path(&lists)];
    fails(&lists_flag, &["00.txt", "pair (0, 9) outside 6 poses"]);
    std::fs::write(lists.join("00.txt"), "").unwrap();
    fails(&lists_flag, &["no training pairs"]);

    // A missing graph.
    let graph = f.root.join("graphs/00/000003.json");
    let kept = std::fs::read(&graph).unwrap();
    std::fs::remove_file(&graph).unwrap();
    fails(&[], &["000003.json", "does not exist"]);
    std::fs::write(&graph, kept).unwrap();

    // A dataset without labels, or without poses.
    let labels = f.root.join("data/sequences/00/labels");
    std::fs::rename(&labels, f.root.join("labels.away")).unwrap();
    fails(&[], &["sequences/00/labels", "no such folder"]);
    std::fs::rename(f.root.join("labels.away"), &labels).unwrap();
    let poses = f.root.join("data/sequences/01/poses.txt");
    std::fs::rename(&poses, f.root.join("poses.away")).unwrap();
    fails(&[], &["sequences/01/poses.txt"]);
    std::fs::rename(f.root.join("poses.away"), &poses).unwrap();

    // A model file that is not a ModelConfig.
    let not_a_model = f.root.join("pairs.json");
    std::fs::write(&not_a_model, "{\"pairs\": []}").unwrap();
    let args = f.args("bad-model", &[]);
    let model_at = args.iter().position(|a| a == "--model").unwrap() + 1;
    let mut args = args;
    args[model_at] = path(&not_a_model).to_string();
    let output = Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(&args)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&output.stderr);
    assert!(
        !output.status.success() && err.contains("pairs.json"),
        "{err}"
    );

    // Resuming a run of another model leaves it as it was.
    f.train("run", &["--epochs", "1"]);
    let state = f.root.join("run/checkpoint/state.json");
    let before = std::fs::read(&state).unwrap();
    let err = f.fails("run", &["--epochs", "2", "--resume", "--node-num", "5"]);
    assert!(
        err.contains("state.json") && err.contains("model.encoder.node_num was 4, is 5"),
        "{err}"
    );
    let err = f.fails("run", &["--epochs", "2"]);
    assert!(err.contains("already there"), "{err}");
    assert_eq!(std::fs::read(&state).unwrap(), before);
}

#[test]
fn train_claims_its_folder_after_the_input_checks() {
    let f = Fixture::new();
    f.train("run", &["--epochs", "1"]);
    let run = f.root.join("run");
    // While another run holds the folder, a training into it is refused and changes nothing.
    let held = semgraph::lock_output(&run).unwrap();
    // What a run killed while writing leaves behind (`write_atomic`'s `NAME.PID-CALL.tmp`), or
    // what the run that holds the folder is writing.
    let stale = [
        run.join("best/model.json.4242-0.tmp"),
        run.join("checkpoint/state.json.4242-1.tmp"),
    ];
    for file in &stale {
        std::fs::write(file, "half").unwrap();
    }
    let state = run.join("checkpoint/state.json");
    let before = std::fs::read(&state).unwrap();
    let err = f.fails("run", &["--epochs", "2", "--resume"]);
    assert!(
        err.contains("another run is writing into this folder") && err.contains(path(&run)),
        "{err}"
    );
    assert_eq!(std::fs::read(&state).unwrap(), before);
    assert!(
        stale.iter().all(|f| f.exists()),
        "removed under another run"
    );
    drop(held);

    // The restart removes the killed run's temporaries and continues.
    f.train("run", &["--epochs", "2", "--resume"]);
    assert!(stale.iter().all(|f| !f.exists()), "stale temporaries kept");
    let epochs = std::fs::read_to_string(run.join("log.jsonl")).unwrap();
    assert_eq!(epochs.lines().count(), 2);

    // Killed after its last epoch's `state.json` but before the log and the removal of the
    // older records (found by the kill test): resuming, with nothing left to train, completes
    // both.
    let first = epochs.lines().next().unwrap();
    std::fs::write(run.join("log.jsonl"), format!("{first}\n")).unwrap();
    let stale = run.join("checkpoint/model-0001.mpk");
    std::fs::copy(run.join("checkpoint/model-0002.mpk"), &stale).unwrap();
    f.train("run", &["--epochs", "2", "--resume"]);
    let log = std::fs::read_to_string(run.join("log.jsonl")).unwrap();
    assert_eq!(log.lines().count(), 2, "{log}");
    assert!(!stale.exists(), "the older record was kept");
}
