//! Helpers shared by the command-line tests: running xtask, writing a small dataset.

use semgraph::calib::write_calib;
use semgraph::labels::write_labels;
use semgraph::math::Iso3;
use semgraph::poses::write_poses;
use semgraph::{Label, Scan};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Runs xtask with `args`; panics with its output when it fails.
pub fn xtask(args: &[&str]) -> Output {
    let out = Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(args)
        .output()
        .expect("run xtask");
    assert!(
        out.status.success(),
        "xtask {args:?} failed:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// Sequence `sequence` of `frames` scans of one car instance and a wall, 10 m apart along z.
pub fn write_dataset(root: &Path, sequence: &str, frames: usize) {
    let seq = semgraph::dataset::SequenceDir::new(root, sequence);
    for f in 0..frames {
        let mut xyz: Vec<[f32; 3]> = (0..200)
            .map(|i| {
                [
                    5.0 + (i % 20) as f32 * 0.1,
                    2.0 + (i / 20) as f32 * 0.1,
                    -1.0,
                ]
            })
            .collect();
        let mut labels = vec![Label::new(10, 1); xyz.len()];
        xyz.extend((0..400).map(|i| {
            [
                -10.0 + (i % 40) as f32 * 0.5,
                12.0,
                -1.5 + (i / 40) as f32 * 0.5,
            ]
        }));
        labels.resize(xyz.len(), Label::new(50, 0));
        Scan {
            remission: vec![0.2; xyz.len()],
            xyz,
        }
        .write(&seq.velodyne(f))
        .unwrap();
        write_labels(&seq.labels(f), &labels).unwrap();
    }
    let poses: Vec<Iso3> = (0..frames)
        .map(|f| Iso3::translation(0.0, 0.0, f as f64 * 10.0))
        .collect();
    write_poses(&seq.poses(), &poses).unwrap();
    write_calib(&seq.calib(), &Iso3::identity()).unwrap();
}

/// Runs xtask with `args`, expecting it to fail; returns its exit code and stderr. Panics
/// when it succeeds or panicked (exit code 101, or `panicked` in its stderr).
pub fn xtask_fails<S: AsRef<std::ffi::OsStr> + std::fmt::Debug>(args: &[S]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(args)
        .output()
        .expect("run xtask");
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    let code = out.status.code().unwrap_or(-1);
    assert!(!out.status.success(), "xtask {args:?} succeeded");
    assert!(
        code != 101 && !stderr.contains("panicked"),
        "xtask {args:?} panicked:\n{stderr}"
    );
    (code, stderr)
}

/// The files under `dir` (recursively; none when it does not exist).
pub fn files_under(dir: &Path) -> Vec<std::path::PathBuf> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut files = Vec::new();
    for entry in entries.flatten().map(|e| e.path()) {
        if entry.is_dir() {
            files.extend(files_under(&entry));
        } else {
            files.push(entry);
        }
    }
    files.sort();
    files
}

/// Max F1 of scored pairs by brute force: every score as the threshold (a pair at or above
/// it claimed a revisit), the best F1 = 2 hits / (claimed + revisits). The oracle the
/// pipeline's metrics are checked against.
pub fn brute_force_max_f1(scores: &[semeval::ScoredPair]) -> f64 {
    let revisits = scores.iter().filter(|p| p.positive).count();
    scores
        .iter()
        .map(|t| {
            let claimed: Vec<_> = scores.iter().filter(|p| p.score >= t.score).collect();
            let hits = claimed.iter().filter(|p| p.positive).count();
            2.0 * hits as f64 / (claimed.len() + revisits) as f64
        })
        .fold(0.0, f64::max)
}

/// A scratch folder with a good 3-frame sequence `00` at `data/` (frames 10 m apart).
pub struct Scratch {
    dir: tempfile::TempDir,
}

impl Scratch {
    /// A new folder with its dataset.
    pub fn new() -> Scratch {
        let dir = tempfile::tempdir().unwrap();
        write_dataset(&dir.path().join("data"), "00", 3);
        Scratch { dir }
    }

    /// A path in the scratch folder, as a string.
    pub fn at(&self, name: &str) -> String {
        path_str(&self.path(name))
    }

    /// A path in the scratch folder.
    pub fn path(&self, name: &str) -> PathBuf {
        self.dir.path().join(name)
    }

    /// The sequence `00` of the dataset.
    pub fn sequence(&self) -> semgraph::dataset::SequenceDir {
        semgraph::dataset::SequenceDir::new(&self.path("data"), "00")
    }

    /// Writes `bytes` to `name` in the scratch folder; returns its path.
    pub fn file(&self, name: &str, bytes: impl AsRef<[u8]>) -> String {
        let path = self.path(name);
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, bytes).unwrap();
        path_str(&path)
    }
}

/// A temporary path as a string.
pub fn path_str(p: &Path) -> String {
    p.to_str().expect("temp paths are UTF-8").to_string()
}

/// `xtask graphs` of sequence `00` of the dataset at `dataset`, written to `out`.
pub fn graphs_args(dataset: &str, out: &str) -> Vec<String> {
    [
        "graphs",
        "--dataset",
        dataset,
        "--sequence",
        "00",
        "--out",
        out,
    ]
    .map(String::from)
    .to_vec()
}
