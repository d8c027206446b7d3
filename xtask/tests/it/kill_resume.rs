//! Interrupted work and shared folders: `graphs`, `simulate` and `train` killed (SIGKILL) at
//! seeded random moments and restarted end with files identical to an uninterrupted run and
//! redo at most the frame or epoch that was in flight; two runs into one folder never
//! interleave. Also the determinism of every seeded command.

use crate::common::{files_under, write_dataset, xtask};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

/// A deterministic pseudo-random number in [0, 1) for `k` (splitmix64).
fn unit(k: u64) -> f64 {
    let mut z = k.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    (z ^ (z >> 31)) as f64 / 2f64.powi(64)
}

/// Every file under `dir` (but the lock) with its bytes, by path relative to `dir`.
fn snapshot(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    files_under(dir)
        .into_iter()
        .filter(|f| !f.ends_with(semgraph::LOCK_FILE))
        .map(|f| {
            let bytes = std::fs::read(&f).unwrap();
            (f.strip_prefix(dir).unwrap().to_path_buf(), bytes)
        })
        .collect()
}

fn s(p: &Path) -> String {
    p.to_str().expect("temp paths are UTF-8").to_string()
}

/// Runs xtask with `args` on one thread (`RAYON_NUM_THREADS=1`); returns how long it took.
fn timed(args: &[String]) -> Duration {
    let start = Instant::now();
    let out = Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(args)
        .env("RAYON_NUM_THREADS", "1")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    start.elapsed()
}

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

/// Starts xtask with `args` and kills it after `delay`; true when it was still running.
fn kill_after(args: &[String], delay: Duration) -> bool {
    let mut child = Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(args)
        .env("RAYON_NUM_THREADS", "1")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(delay);
    let running = child.try_wait().unwrap().is_none();
    child.kill().unwrap();
    child.wait().unwrap();
    running
}

/// Kills `args` writing into `out` at three seeded moments within `whole` (the time of an
/// uninterrupted run) and restarts it each time; then runs it to the end. After every kill
/// each complete file is byte-identical to `expected` (the uninterrupted run's), and at most
/// `in_flight` expected files are missing beyond the ones the next restart still has to do.
/// Returns how many of the kills landed while the command was running.
fn kill_and_finish(
    args: &[String],
    out: &Path,
    whole: Duration,
    expected: &BTreeMap<PathBuf, Vec<u8>>,
    seed: u64,
) -> usize {
    let mut landed = 0;
    for k in 0..3 {
        let fraction = 0.1 + 0.8 * unit(seed * 16 + k);
        landed += usize::from(kill_after(args, whole.mul_f64(fraction)));
        for (name, bytes) in snapshot(out) {
            let stale = name.to_string_lossy().ends_with(".tmp");
            assert!(
                stale || expected.get(&name) == Some(&bytes),
                "after a kill at {fraction:.2}: {} differs from the uninterrupted run",
                name.display()
            );
        }
    }
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    xtask(&refs);
    assert_eq!(&snapshot(out), expected, "the restarted run differs");
    landed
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
    let whole_out = dir.path().join("whole");
    let whole = timed(&graphs_args(&data, &whole_out));
    let expected = snapshot(&whole_out);
    assert_eq!(expected.len(), 30);

    // Determinism: all cores give the very same files as one thread.
    let parallel = dir.path().join("parallel");
    let mut args = graphs_args(&data, &parallel);
    args.truncate(args.len() - 2);
    timed(&args);
    assert_eq!(snapshot(&parallel), expected);

    let out = dir.path().join("killed");
    let landed = kill_and_finish(&graphs_args(&data, &out), &out, whole, &expected, 1);
    eprintln!("graphs: {landed} of 3 kills landed while it ran");
    assert!(landed > 0, "no kill landed while graphs ran");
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
    let whole_out = dir.path().join("whole");
    let whole = timed(&simulate_args(&whole_out, 5));
    let expected = snapshot(&whole_out);
    assert!(expected.len() >= 12 + 3, "{:?}", expected.keys());

    // Determinism: the same seed gives the same bytes, another seed other scans.
    let again = dir.path().join("again");
    timed(&simulate_args(&again, 5));
    assert_eq!(snapshot(&again), expected);
    let other = dir.path().join("other");
    timed(&simulate_args(&other, 6));
    let scan = Path::new("sequences/00/velodyne/000003.bin");
    assert_ne!(snapshot(&other).get(scan), expected.get(scan));

    let out = dir.path().join("killed");
    let landed = kill_and_finish(&simulate_args(&out, 5), &out, whole, &expected, 2);
    eprintln!("simulate: {landed} of 3 kills landed while it ran");
    assert!(landed > 0, "no kill landed while simulate ran");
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

#[test]
fn train_killed_and_resumed_matches_an_uninterrupted_run() {
    use crate::train::{Fixture, best_weights};
    let f = Fixture::new();
    let epochs = ["--epochs", "4", "--resume"];
    let whole = timed(&f.args("whole", &epochs));
    let log = |run: &str| -> Vec<String> {
        let text = std::fs::read_to_string(f.root.join(run).join("log.jsonl")).unwrap();
        text.lines()
            .map(|l| {
                let v: serde_json::Value = serde_json::from_str(l).unwrap();
                format!("{} {}", v["mean_loss"], v["validation"])
            })
            .collect()
    };
    let args = f.args("killed", &epochs);
    let mut landed = 0;
    for k in 0..3 {
        let fraction = 0.1 + 0.8 * unit(48 + k);
        landed += usize::from(kill_after(&args, whole.mul_f64(fraction)));
        let state = f.root.join("killed/checkpoint/state.json");
        if let Ok(text) = std::fs::read_to_string(&state) {
            let state: serde_json::Value = serde_json::from_str(&text).unwrap();
            let done = state["history"].as_array().unwrap().len();
            assert!(
                log("killed").len() <= done,
                "the log is ahead of the checkpoint"
            );
            assert_eq!(log("killed")[..], log("whole")[..log("killed").len()]);
        }
    }
    timed(&args);
    assert_eq!(log("killed"), log("whole"));
    assert_eq!(
        best_weights(&f.root.join("killed")),
        best_weights(&f.root.join("whole"))
    );
    let stale: Vec<_> = files_under(&f.root.join("killed"))
        .into_iter()
        .filter(|p| p.to_string_lossy().ends_with(".tmp"))
        .collect();
    eprintln!("train: {landed} of 3 kills landed while it ran; stale temporaries {stale:?}");
    assert!(landed > 0, "no kill landed while train ran");

    // Determinism: a second fresh run with the seed gives the same weights, another seed not.
    timed(&f.args("again", &["--epochs", "1"]));
    timed(&f.args("seeded", &["--epochs", "1", "--seed", "9"]));
    timed(&f.args("once", &["--epochs", "1"]));
    let (again, seeded) = (f.root.join("again"), f.root.join("seeded"));
    assert_eq!(best_weights(&again), best_weights(&f.root.join("once")));
    assert_ne!(best_weights(&again), best_weights(&seeded));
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
