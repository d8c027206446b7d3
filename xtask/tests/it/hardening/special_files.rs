//! Defect 7: a FIFO named as a scan in `velodyne/` made `graphs` wait for a writer until it
//! was killed. Now every reader of semgraph opens a path only once it is a regular file (or
//! a link to one), and refuses a FIFO, a device or a folder, naming it.

use super::{Scratch, graphs_args};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

#[test]
fn graphs_refuses_a_fifo_in_velodyne_at_once() {
    let sc = Scratch::new();
    let fifo = sc.sequence().velodyne(3);
    let made = Command::new("mkfifo").arg(&fifo).status();
    if !made.is_ok_and(|s| s.success()) {
        eprintln!("skipping: mkfifo is not available");
        return;
    }
    // A label file for the frame, so that the scan is the first file read.
    std::fs::copy(sc.sequence().labels(0), sc.sequence().labels(3)).unwrap();
    let poses = std::fs::read_to_string(sc.sequence().poses()).unwrap();
    let last = poses.lines().last().unwrap().to_string();
    std::fs::write(sc.sequence().poses(), format!("{poses}{last}\n")).unwrap();
    let a = graphs_args(&sc, "g");
    let mut child = Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(&a)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let started = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if started.elapsed() > Duration::from_secs(60) {
            child.kill().unwrap();
            child.wait().unwrap();
            panic!("graphs still waits on the FIFO after 60 s");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let output = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&output.stderr);
    assert!(
        !output.status.success() && output.status.code() != Some(101),
        "{err}"
    );
    assert!(
        err.contains("000003.bin") && err.contains("a FIFO, not a regular file"),
        "{err}"
    );
}
