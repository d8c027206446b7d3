//! Settings records: what a resumable output folder was made with, written beside its files
//! and compared by every later run that would add to it. A run with other settings (another
//! class map, descriptor, dataset or seed) is refused instead of counting the other run's
//! files as its own.

use crate::io::{read_text, write_atomic};
use crate::{Error, Result};
use serde::Serialize;
use serde_json::Value;
use std::path::Path;

/// Checks `settings` against the record at `path`, or writes the record (atomically) when
/// there is none yet: a folder made before records existed is taken as made with these
/// settings. A record that matches is left as it is (its file is not written again).
///
/// # Errors
/// [`Error::OtherSettings`] naming the record and the first setting that differs;
/// [`Error::Json`] when the record is not JSON; [`Error::Io`] when it cannot be read or
/// written.
///
/// ```
/// use semgraph::settings::check_or_record;
/// let dir = tempfile::tempdir().unwrap();
/// let record = dir.path().join("settings.json");
/// check_or_record(&record, &serde_json::json!({"seed": 1})).unwrap();
/// check_or_record(&record, &serde_json::json!({"seed": 1})).unwrap();
/// let err = check_or_record(&record, &serde_json::json!({"seed": 2})).unwrap_err();
/// assert!(err.to_string().contains("seed: 1 before, 2 now"));
/// ```
pub fn check_or_record(path: &Path, settings: &impl Serialize) -> Result<()> {
    let text = serde_json::to_string_pretty(settings).map_err(|e| Error::json(path, e))?;
    if !path.exists() {
        return write_atomic(path, text.as_bytes());
    }
    // Both sides are read from text: serde_json reads a float to within an ulp, the same way
    // for the same digits, so equal settings compare equal.
    let parse = |text: &str| serde_json::from_str::<Value>(text).map_err(|e| Error::json(path, e));
    match first_difference(&parse(&read_text(path)?)?, &parse(&text)?) {
        None => Ok(()),
        Some(difference) => Err(Error::OtherSettings {
            path: path.into(),
            difference,
        }),
    }
}

/// The first setting that differs between two records, as `key.path: OLD before, NEW now`.
fn first_difference(before: &Value, now: &Value) -> Option<String> {
    fn walk(at: &str, before: &Value, now: &Value) -> Option<String> {
        let key = |k: &str| {
            if at.is_empty() {
                k.to_string()
            } else {
                format!("{at}.{k}")
            }
        };
        match (before, now) {
            (Value::Object(b), Value::Object(n)) => {
                let keys = b.keys().chain(n.keys().filter(|k| !b.contains_key(*k)));
                keys.into_iter().find_map(|k| {
                    let null = Value::Null;
                    walk(
                        &key(k),
                        b.get(k).unwrap_or(&null),
                        n.get(k).unwrap_or(&null),
                    )
                })
            }
            (Value::Array(b), Value::Array(n)) if b.len() == n.len() => b
                .iter()
                .zip(n)
                .enumerate()
                .find_map(|(i, (b, n))| walk(&key(&i.to_string()), b, n)),
            _ if before == now => None,
            _ => Some(format!(
                "{}: {} before, {} now",
                if at.is_empty() { "settings" } else { at },
                short(before),
                short(now)
            )),
        }
    }
    walk("", before, now)
}

/// A value as compact JSON, cut to 80 characters.
fn short(value: &Value) -> String {
    let text = value.to_string();
    match text.char_indices().nth(80) {
        Some((at, _)) => format!("{}...", &text[..at]),
        None => text,
    }
}

/// A fingerprint of a file's bytes (64-bit FNV-1a, in hex): what a record keeps of an
/// input it cannot hold whole (a dataset's `poses.txt`). `None` when there is no such file.
///
/// # Errors
/// [`Error::Io`] or [`Error::NotAFile`] naming the file when it exists but cannot be read.
pub fn file_fingerprint(path: &Path) -> Result<Option<String>> {
    if !path.exists() {
        return Ok(None);
    }
    let hash = crate::io::read(path)?
        .iter()
        .fold(0xcbf2_9ce4_8422_2325_u64, |h, &b| {
            (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
        });
    Ok(Some(format!("{hash:016x}")))
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn the_first_difference_is_named_by_its_key_path() {
        let before = json!({"graph": {"descriptor": "BoundingBox", "edge": 5.0}, "seed": 1});
        let now = json!({"graph": {"descriptor": "Fpfh", "edge": 5.0}, "seed": 1});
        assert_eq!(
            first_difference(&before, &now).unwrap(),
            "graph.descriptor: \"BoundingBox\" before, \"Fpfh\" now"
        );
        assert_eq!(first_difference(&before, &before), None);
        let added = json!({"graph": {"descriptor": "BoundingBox", "edge": 5.0}, "seed": 1, "x": 2});
        assert_eq!(
            first_difference(&before, &added).unwrap(),
            "x: null before, 2 now"
        );
    }

    #[test]
    fn settings_of_f32_values_match_their_own_record() {
        // 0.03_f32 is 0.029999999329447746 as f64, which serde_json reads back as
        // ...743 (within an ulp): read from the same text, both sides agree.
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("record.json");
        let settings = json!({"range_noise": 0.03_f32, "elevation": -1.3322582_f32});
        check_or_record(&path, &settings).unwrap();
        check_or_record(&path, &settings).unwrap();
    }

    #[test]
    fn a_matching_record_is_not_written_again() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("record.json");
        check_or_record(&path, &json!({"a": [1, 2]})).unwrap();
        let written = std::fs::metadata(&path).unwrap().modified().unwrap();
        std::thread::sleep(std::time::Duration::from_millis(20));
        check_or_record(&path, &json!({"a": [1, 2]})).unwrap();
        assert_eq!(
            std::fs::metadata(&path).unwrap().modified().unwrap(),
            written
        );
        let err = check_or_record(&path, &json!({"a": [1, 3]})).unwrap_err();
        assert!(err.to_string().contains("a.1: 2 before, 3 now"), "{err}");
    }

    #[test]
    fn fingerprints_follow_the_bytes() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("poses.txt");
        assert_eq!(file_fingerprint(&path).unwrap(), None);
        std::fs::write(&path, "1 0 0").unwrap();
        let first = file_fingerprint(&path).unwrap().unwrap();
        std::fs::write(&path, "1 0 1").unwrap();
        assert_ne!(file_fingerprint(&path).unwrap().unwrap(), first);
        // FNV-1a of the empty input is its offset basis.
        std::fs::write(&path, "").unwrap();
        assert_eq!(
            file_fingerprint(&path).unwrap().unwrap(),
            "cbf29ce484222325"
        );
    }
}
