//! Interrupted work and shared folders: `graphs`, `simulate`, `train` and `reproduce` killed
//! (SIGKILL) at seeded moments inside their work and restarted end with files identical to an
//! uninterrupted run and redo at most the frame or epoch that was in flight (`killed`); two
//! runs into one folder never interleave. Also the determinism of every seeded command.

use crate::common::write_dataset;
use crate::killed::{Folder, killed_and_restarted, s, scan_of_labels, snapshot, timed};
use std::path::Path;
use std::process::{Command, Output};

/// Runs xtask with `a` and with `b` at the same time; returns both outputs.
fn run_together(a: &[String], b: &[String]) -> (Output, Output) {
    let spawn = |args: &[String]| {
        Command::new(env!("CARGO_BIN_EXE_xtask"))
            .args(args)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap()
    };
    let (a, b) = (spawn(a), spawn(b));
    (a.wait_with_output().unwrap(), b.wait_with_output().unwrap())
}

/// `graphs` of a 30-frame sequence on one thread.
fn graphs_args(data: &Path, out: &Path) -> Vec<String> {
    ["graphs", "--dataset", &s(data), "--sequence", "00"]
        .into_iter()
        .map(String::from)
        .chain(["--out".into(), s(out), "--jobs".into(), "1".into()])
        .collect()
}

#[test]
fn graphs_killed_and_restarted_match_an_uninterrupted_run() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    write_dataset(&data, "00", 30);
    let (out, whole) = (dir.path().join("run"), dir.path().join("whole"));
    let args = graphs_args(&data, &out);
    killed_and_restarted(&args, &out, &whole, Folder::default(), 1);
    let expected = snapshot(&whole);
    assert_eq!(
        expected.len(),
        30 + 1,
        "30 graphs and the folder's settings record"
    );

    // Determinism: all cores give the very same files as one thread.
    let parallel = dir.path().join("parallel");
    let mut args = graphs_args(&data, &parallel);
    args.truncate(args.len() - 2);
    timed(&args);
    assert_eq!(snapshot(&parallel), expected);
}

#[test]
fn two_graphs_runs_into_one_folder_do_not_interleave() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    write_dataset(&data, "00", 30);
    let whole_out = dir.path().join("whole");
    timed(&graphs_args(&data, &whole_out));
    let expected = snapshot(&whole_out);

    let out = dir.path().join("shared");
    let args = graphs_args(&data, &out);
    let (a, b) = run_together(&args, &args);
    let refused = [&a, &b]
        .iter()
        .filter(|o| {
            let err = String::from_utf8_lossy(&o.stderr);
            !o.status.success() && err.contains("another run is writing into this folder")
        })
        .count();
    let succeeded = [&a, &b].iter().filter(|o| o.status.success()).count();
    assert!(succeeded >= 1 && succeeded + refused == 2, "{a:?}\n{b:?}");
    assert_eq!(snapshot(&out), expected);
}

/// `simulate` of frames 0..6 of the generated loop with a 16-beam sensor, on one thread.
fn simulate_args(out: &Path, seed: u64) -> Vec<String> {
    let words = [
        "simulate",
        "--sequence",
        "00",
        "--trajectory",
        "generated",
        "--lidar",
    ];
    words
        .into_iter()
        .map(String::from)
        .chain(["vlp16", "--frames", "0..6", "--jobs", "1", "--seed"].map(String::from))
        .chain([seed.to_string(), "--out".into(), s(out)])
        .collect()
}

#[test]
fn simulate_killed_and_restarted_matches_an_uninterrupted_run() {
    let dir = tempfile::tempdir().unwrap();
    let (out, whole) = (dir.path().join("run"), dir.path().join("whole"));
    killed_and_restarted(&simulate_args(&out, 5), &out, &whole, SIMULATED, 2);
    let expected = snapshot(&whole);
    assert!(expected.len() >= 12 + 3, "{:?}", expected.keys());

    // Determinism: the same seed gives the same bytes, another seed other scans.
    let again = dir.path().join("again");
    timed(&simulate_args(&again, 5));
    assert_eq!(snapshot(&again), expected);
    let other = dir.path().join("other");
    timed(&simulate_args(&other, 6));
    let scan = Path::new("sequences/00/velodyne/000003.bin");
    assert_ne!(snapshot(&other).get(scan), expected.get(scan));
}

#[test]
fn two_simulate_runs_with_other_seeds_into_one_folder_do_not_mix() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("shared");
    let (a, b) = run_together(&simulate_args(&out, 5), &simulate_args(&out, 6));
    let winner = match (a.status.success(), b.status.success()) {
        (true, false) => 5,
        (false, true) => 6,
        _ => panic!("exactly one run may write the folder:\n{a:?}\n{b:?}"),
    };
    let alone = dir.path().join("alone");
    timed(&simulate_args(&alone, winner));
    assert_eq!(snapshot(&out), snapshot(&alone));
}

/// A training run's files written again as it goes (see `Folder::rewritten`).
const TRAINING_RUN: Folder = Folder {
    timed: &[],
    nondeterministic: &["checkpoint/optimizer-"],
    rewritten: &["checkpoint/", "log.jsonl", "best/model.", "summary.json"],
    done_when: None,
};

/// A simulated sequence's files written again by every start.
const SIMULATED: Folder = Folder {
    timed: &[],
    nondeterministic: &[],
    rewritten: &["semsim.json", "poses.txt", "calib.txt"],
    done_when: Some(scan_of_labels),
};

#[test]
fn train_killed_and_resumed_matches_an_uninterrupted_run() {
    use crate::train::{Fixture, best_weights};
    let f = Fixture::new();
    let args = f.args("run", &["--epochs", "4", "--resume"]);
    let (out, whole) = (f.root.join("run"), f.root.join("whole"));
    killed_and_restarted(&args, &out, &whole, TRAINING_RUN, 3);
    assert_eq!(best_weights(&out), best_weights(&whole));

    // Determinism: a second fresh run with the seed gives the same weights, another seed not.
    timed(&f.args("again", &["--epochs", "1"]));
    timed(&f.args("seeded", &["--epochs", "1", "--seed", "9"]));
    timed(&f.args("once", &["--epochs", "1"]));
    let (again, seeded) = (f.root.join("again"), f.root.join("seeded"));
    assert_eq!(best_weights(&again), best_weights(&f.root.join("once")));
    assert_ne!(best_weights(&again), best_weights(&seeded));
}

/// `reproduce`'s miniature run (the one of `reproduce_quick`): two generated worlds and the
/// validation one, every 20th frame, the paper's model and SGPR for two epochs, no sweeps,
/// no released checkpoints, the first 20 frames of 08 driven for the ATE tables; one job.
fn reproduce_args(out: &Path) -> Vec<String> {
    let words = [
        "reproduce",
        "--quick",
        "--train-sequences",
        "01",
        "--validation-sequence",
        "11",
        "--test-sequences",
        "08",
        "--stride",
        "20",
        "--epochs",
        "2",
        "--node-counts",
        "none",
        "--no-sweeps",
        "--no-released",
        "--trajectory-sequences",
        "08",
        "--trajectory-frames",
        "20",
        "--jobs",
        "1",
        "--out",
    ];
    words
        .into_iter()
        .map(String::from)
        .chain([s(out)])
        .collect()
}

#[test]
#[ignore = "about 3 minutes (the uninterrupted run alone takes 85 to 110 s); run with --ignored"]
fn reproduce_killed_and_restarted_matches_an_uninterrupted_run() {
    let dir = tempfile::tempdir().unwrap();
    let (out, whole) = (dir.path().join("run"), dir.path().join("whole"));
    let folder = Folder {
        timed: &["log.jsonl", "tables.md"],
        // A model's record holds burn's parameter ids (random per process); results.json
        // holds the measured encoding speed, a trajectory run's metrics.json its speed. The
        // trained scores and the trajectories are compared byte for byte.
        nondeterministic: &["models/", "results.json", "metrics.json"],
        rewritten: &[
            "checkpoint/",
            "log.jsonl",
            "best/model.",
            "semsim.json",
            "poses.txt",
            "calib.txt",
            // The tables stage, measured again from the scores by every start (about 1 s).
            "results.json",
            "plots/",
        ],
        done_when: Some(scan_of_labels),
    };
    killed_and_restarted(&reproduce_args(&out), &out, &whole, folder, 4);
    for file in [
        "results.json",
        "scores/ours/08.csv",
        "models/sgpr/model.mpk",
        "scores/sc/08.csv",
    ] {
        assert!(whole.join(file).is_file(), "{file}");
    }
}

#[test]
fn generated_pairs_are_a_function_of_the_seed() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    write_dataset(&data, "00", 30);
    let pairs = |name: &str, seed: &str| {
        let out = dir.path().join(name);
        let words = [
            "pairs",
            "--dataset",
            &s(&data),
            "--sequence",
            "00",
            "--seed",
            seed,
        ];
        let args: Vec<String> = words.into_iter().map(String::from).collect();
        timed(&[args, vec!["--out".into(), s(&out)]].concat());
        std::fs::read(out).unwrap()
    };
    let first = pairs("a.txt", "3");
    assert!(String::from_utf8_lossy(&first).lines().count() > 30);
    assert_eq!(pairs("b.txt", "3"), first);
    assert_ne!(pairs("c.txt", "4"), first);
}
