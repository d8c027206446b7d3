//! The machinery of the kill tests: a command killed with SIGKILL at seeded moments and
//! restarted must end with the folder of an uninterrupted run and must not redo finished
//! work. One helper for every command ([`killed_and_restarted`]); what differs between
//! commands is said by a [`Folder`].

use crate::common::files_under;
use std::collections::BTreeMap;
use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// A deterministic pseudo-random number in [0, 1) for `k` (splitmix64).
pub fn unit(k: u64) -> f64 {
    let mut z = k.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    (z ^ (z >> 31)) as f64 / 2f64.powi(64)
}

/// Every file under `dir` (but the lock) with its bytes, by path relative to `dir`.
pub fn snapshot(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    files_under(dir)
        .into_iter()
        .filter(|f| !f.ends_with(semgraph::LOCK_FILE))
        .map(|f| {
            let bytes = std::fs::read(&f).unwrap();
            (f.strip_prefix(dir).unwrap().to_path_buf(), bytes)
        })
        .collect()
}

/// An xtask argument from a path.
pub fn s(p: &Path) -> String {
    p.to_str().expect("temp paths are UTF-8").to_string()
}

/// xtask with `args`, on one thread (`RAYON_NUM_THREADS=1`).
fn one_thread(args: &[String]) -> Command {
    let mut command = Command::new(env!("CARGO_BIN_EXE_xtask"));
    command.args(args).env("RAYON_NUM_THREADS", "1");
    command
}

/// Runs xtask with `args` on one thread (`RAYON_NUM_THREADS=1`); returns how long it took.
pub fn timed(args: &[String]) -> Duration {
    let start = Instant::now();
    let out = one_thread(args).output().unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    start.elapsed()
}

/// Starts xtask with `args` on one thread, polls `progress` (its pieces of finished work)
/// every millisecond until it reaches `target`, waits `fraction` of the time the last piece
/// took (no wait when the target is the first piece seen: that time holds the start-up), and
/// kills it; true when it was still running.
fn kill_inside(
    args: &[String],
    progress: impl Fn() -> usize,
    target: usize,
    fraction: f64,
) -> bool {
    let mut child = one_thread(args)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let (mut count, mut changed, mut last_piece) = (progress(), None, Duration::ZERO);
    while count < target {
        if child.try_wait().unwrap().is_some() {
            return false;
        }
        std::thread::sleep(Duration::from_millis(1));
        let now = progress();
        if now != count {
            let at = Instant::now();
            last_piece = changed.map_or(Duration::ZERO, |c| at - c);
            (count, changed) = (now, Some(at));
        }
    }
    std::thread::sleep(last_piece.mul_f64(fraction));
    let running = child.try_wait().unwrap().is_none();
    child.kill().unwrap();
    child.wait().unwrap();
    running
}

/// What a command's output folder holds, beyond files written once and never again.
#[derive(Clone, Copy, Default)]
pub struct Folder<'a> {
    /// Paths (relative to the folder) whose bytes differ between any two runs, compared by
    /// their presence only: a log of what each invocation did, which a restarted run rightly
    /// extends, and text holding wall-clock figures (`reproduce`'s `log.jsonl` and
    /// `tables.md`, whose measured numbers but the speed are also in `results.json`).
    pub timed: &'a [&'a str],
    /// Path prefixes whose bytes are compared by their presence only, because they differ
    /// between two processes that did the same work: AdamW's record in a training
    /// checkpoint (a map keyed by burn's random parameter ids, written in hash order; the
    /// weights and the log are compared), and `reproduce`'s trained models and what is scored
    /// with them (the paper's model does not train bit-identically twice yet, see
    /// FUZZING.md). They are still checked for being done again.
    pub nondeterministic: &'a [&'a str],
    /// Pieces of the paths (relative to the folder) of files written again as the work
    /// goes on or by every start: a training run's checkpoint (`checkpoint/`: the records of
    /// an epoch are in flight until `state.json` names them) and `log.jsonl` (every epoch),
    /// `best/model.` (every better epoch) and `summary.json` (every start); a simulated
    /// sequence's `semsim.json`, `poses.txt` and `calib.txt` (by every start, with the same
    /// bytes: no work); `reproduce`'s `results.json` and `plots/` (its last stage, measured
    /// again by every start). Compared at the end only; a `.jsonl` one's lines after a kill
    /// must begin the uninterrupted run's, and each of its lines is a piece of finished work
    /// (an epoch).
    pub rewritten: &'a [&'a str],
    /// For a file written before the one that marks its piece of work done, that marker
    /// (a simulated frame's `.label` files are written before its `.bin`,
    /// [`scan_of_labels`]); while the marker is missing the file is work in flight.
    pub done_when: Option<fn(&Path) -> Option<PathBuf>>,
}

/// The `.bin` of a simulated frame's `labels/` or `predictions/` `.label` file: the frame is
/// done once its scan is written, last.
pub fn scan_of_labels(name: &Path) -> Option<PathBuf> {
    let parent = name.parent()?;
    let dir = parent.file_name()?;
    let is_labels = dir == "labels" || dir == semsim::PREDICTIONS_DIR;
    (is_labels && name.extension()? == "label").then(|| {
        parent
            .with_file_name("velodyne")
            .join(name.file_name().unwrap_or_default())
            .with_extension("bin")
    })
}

/// Whether a JSON key holds a wall-clock measurement (differs between any two runs).
fn is_timing(key: &str) -> bool {
    key.ends_with("seconds") || key.ends_with("per_second")
}

/// `value` without its timing fields, at any depth.
fn without_timing(value: &mut serde_json::Value) {
    match value {
        serde_json::Value::Object(map) => {
            map.retain(|k, _| !is_timing(k));
            map.values_mut().for_each(without_timing);
        }
        serde_json::Value::Array(items) => items.iter_mut().for_each(without_timing),
        _ => {}
    }
}

/// What identifies an epoch of a training log: its line's wall-clock figures (an epoch
/// trained again has other ones), to 9 significant digits: a resumed run writes the log again
/// from `state.json`, and serde_json reads a float back to within an ulp only.
fn epoch_identity(line: &str) -> String {
    let Ok(v) = serde_json::from_str::<serde_json::Value>(line) else {
        return line.to_string();
    };
    let figure = |key: &str| {
        v[key]
            .as_f64()
            .map(|x| format!("{x:.8e}"))
            .unwrap_or_default()
    };
    format!(
        "seconds {} pairs/s {}",
        figure("seconds"),
        figure("pairs_per_second")
    )
}

/// A burn record (`.mpk`, named MessagePack) without its parameter ids: burn gives every
/// parameter a random id when a model is made (`ParamId`, 13 base-32 characters), so the
/// records of two runs with the same weights differ in those ids. Each `"id"` key's string
/// value is replaced by an empty one.
fn without_param_ids(bytes: &[u8]) -> Vec<u8> {
    const KEY: [u8; 3] = [0xa2, b'i', b'd']; // fixstr "id"
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        let value = bytes.get(i + KEY.len()).copied();
        if bytes[i..].starts_with(&KEY) && value.is_some_and(|m| (0xa0..=0xbf).contains(&m)) {
            let len = usize::from(value.unwrap_or(0xa0) - 0xa0);
            out.extend_from_slice(&KEY);
            out.push(0xa0);
            i += KEY.len() + 1 + len;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    out
}

/// `bytes` of file `name` as compared between runs: JSON (and JSON-lines) files without
/// their timing fields, burn records without their parameter ids; other files as they are.
fn comparable_bytes(name: &Path, bytes: Vec<u8>) -> Vec<u8> {
    let ext = name.extension().and_then(|e| e.to_str());
    if ext == Some("mpk") {
        return without_param_ids(&bytes);
    }
    let normalise = |text: &str| -> Option<String> {
        let mut v: serde_json::Value = serde_json::from_str(text).ok()?;
        without_timing(&mut v);
        Some(v.to_string())
    };
    let text = String::from_utf8_lossy(&bytes);
    let normalised = match ext {
        Some("json") => normalise(&text),
        Some("jsonl") => text
            .lines()
            .map(normalise)
            .collect::<Option<Vec<_>>>()
            .map(|l| l.join("\n")),
        _ => None,
    };
    normalised.map_or(bytes, String::into_bytes)
}

impl Folder<'_> {
    /// The folder's files as compared between runs: [`comparable_bytes`] of every file but
    /// the lock, and nothing of the timed ones.
    pub fn comparable(&self, dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
        snapshot(dir)
            .into_iter()
            .map(|(name, bytes)| {
                let bytes = if self.is_timed(&name) || self.is_nondeterministic(&name) {
                    Vec::new()
                } else {
                    comparable_bytes(&name, bytes)
                };
                (name, bytes)
            })
            .collect()
    }

    fn is_timed(&self, name: &Path) -> bool {
        self.timed.iter().any(|t| name == Path::new(t))
    }

    fn is_nondeterministic(&self, name: &Path) -> bool {
        let name = name.to_string_lossy();
        self.nondeterministic.iter().any(|p| name.starts_with(p))
    }

    fn is_rewritten(&self, name: &Path) -> bool {
        let name = name.to_string_lossy();
        self.rewritten.iter().any(|r| name.contains(r))
    }

    /// The finished work in `dir`, each piece with what identifies that very piece: a file
    /// written once by its inode and modification time (a file written again, even with the
    /// same bytes, gets another inode from `write_atomic`'s rename), an epoch by its line of
    /// a rewritten `.jsonl` log with its wall-clock figures (an epoch trained again has other
    /// timings). Also read while the command runs: a file gone since it was listed is skipped.
    fn finished_work(&self, dir: &Path) -> BTreeMap<String, String> {
        let mut work = BTreeMap::new();
        for file in files_under(dir) {
            let name = file.strip_prefix(dir).unwrap().to_path_buf();
            let skipped = file.ends_with(semgraph::LOCK_FILE)
                || name.to_string_lossy().ends_with(".tmp")
                || self.is_timed(&name);
            if skipped {
                continue;
            }
            let marker = self.done_when.and_then(|marker_of| marker_of(&name));
            if marker.is_some_and(|m| !dir.join(m).exists()) {
                continue;
            }
            if !self.is_rewritten(&name) {
                let Ok(meta) = std::fs::metadata(&file) else {
                    continue;
                };
                let identity = format!(
                    "inode {} mtime {}.{}",
                    meta.ino(),
                    meta.mtime(),
                    meta.mtime_nsec()
                );
                work.insert(name.display().to_string(), identity);
            } else if name.extension().is_some_and(|e| e == "jsonl") {
                let Ok(text) = std::fs::read_to_string(&file) else {
                    continue;
                };
                for (k, line) in text.lines().enumerate() {
                    work.insert(
                        format!("{} line {}", name.display(), k + 1),
                        epoch_identity(line),
                    );
                }
            }
        }
        work
    }

    /// Checks the folder after a kill against `expected`: every file of the uninterrupted
    /// run's that is there is the same, but rewritten files, whose JSON lines must begin the
    /// uninterrupted run's (files that are not in `expected`, temporaries and a training
    /// checkpoint's earlier records, are removed later and checked by the end's comparison).
    fn check_after_kill(&self, dir: &Path, expected: &BTreeMap<PathBuf, Vec<u8>>, kill: u64) {
        for (name, bytes) in self.comparable(dir) {
            let Some(whole) = expected.get(&name) else {
                continue;
            };
            if self.is_nondeterministic(&name) {
                continue;
            }
            if !self.is_rewritten(&name) {
                assert!(
                    &bytes == whole,
                    "after kill {kill}: {} differs from the uninterrupted run",
                    name.display()
                );
            } else if name.extension().is_some_and(|e| e == "jsonl") {
                let (now, all) = (
                    String::from_utf8_lossy(&bytes),
                    String::from_utf8_lossy(whole),
                );
                let lines: Vec<&str> = now.lines().collect();
                assert!(
                    all.lines().take(lines.len()).eq(lines.iter().copied())
                        && lines.len() <= all.lines().count(),
                    "after kill {kill}: {} is not a beginning of the uninterrupted run's",
                    name.display()
                );
            }
        }
    }
}

/// Adds `now` to the finished work seen so far, checking that each piece seen before is
/// still the very same.
fn keep(finished: &mut BTreeMap<String, String>, now: BTreeMap<String, String>) {
    for (piece, identity) in now {
        let before = finished
            .entry(piece.clone())
            .or_insert_with(|| identity.clone());
        assert_eq!(*before, identity, "{piece} was done again after a restart");
    }
}

/// Runs `args` (which write into `out`) uninterrupted, moves that folder to `baseline` (so
/// that both runs write the very same paths), then runs `args` again, killed with SIGKILL
/// three times and restarted after each kill, and lets the last start finish. Each kill comes
/// once a number of pieces of finished work drawn from `seed` is there (one more than the last
/// start found, up to half of what was left), plus a drawn fraction of the last piece's
/// time: so it lands inside the work, however fast the machine is at that moment. Checks:
///
/// - after every kill, the files of the uninterrupted run that are there agree with it
///   ([`Folder::check_after_kill`]);
/// - nothing finished is done again: every piece of finished work found after a kill (a
///   file, an epoch) is the very same at the end, so a kill loses only the work in flight
///   (one file, or one epoch, with one job);
/// - the finished folder equals the uninterrupted run's ([`Folder::comparable`]): the same
///   files, no temporary left;
/// - at least one kill landed while the command ran (else the test proved nothing).
pub fn killed_and_restarted(
    args: &[String],
    out: &Path,
    baseline: &Path,
    folder: Folder,
    seed: u64,
) {
    let whole = timed(args);
    std::fs::rename(out, baseline).unwrap();
    let expected = folder.comparable(baseline);
    let pieces = folder.finished_work(baseline).len();
    let (mut landed, mut done) = (0, 0);
    let mut finished = BTreeMap::new();
    for k in 0..3 {
        let room = pieces.saturating_sub(done + 1) as f64 / 2.0;
        let target = done + 1 + (room * unit(seed * 16 + k)) as usize;
        let progress = || folder.finished_work(out).len();
        landed += usize::from(kill_inside(args, progress, target, unit(seed * 16 + 8 + k)));
        folder.check_after_kill(out, &expected, k);
        let now = folder.finished_work(out);
        done = now.len();
        keep(&mut finished, now);
    }
    let kept = finished.len();
    timed(args);
    keep(&mut finished, folder.finished_work(out));
    let name = args.first().map_or("", String::as_str);
    let restarted = folder.comparable(out);
    let differing: Vec<&PathBuf> = restarted
        .keys()
        .chain(expected.keys())
        .filter(|f| restarted.get(*f) != expected.get(*f))
        .collect();
    assert!(
        differing.is_empty(),
        "{name}: the restarted run differs in {differing:?}"
    );
    eprintln!(
        "{name}: {landed} of 3 kills landed while it ran ({:.1} s uninterrupted); {} pieces of work finished before a kill were kept",
        whole.as_secs_f64(),
        kept
    );
    assert!(landed > 0, "no kill landed while {name} ran");
}
