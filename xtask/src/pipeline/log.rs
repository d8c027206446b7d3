//! `OUT/log.jsonl`: one JSON line per piece of work a reproduction run did or reused.

use anyhow::Context;
use serde::Serialize;
use std::io::Write;
use std::path::PathBuf;
use std::sync::Mutex;

/// The run's log file.
pub struct RunLog {
    path: PathBuf,
    lock: Mutex<()>,
}

/// One line of the log.
#[derive(Serialize)]
struct Line<'a> {
    stage: &'a str,
    item: &'a str,
    seconds: f64,
    reused: bool,
    #[serde(skip_serializing_if = "serde_json::Value::is_null")]
    details: serde_json::Value,
}

impl RunLog {
    /// The log at `path` (appended to: a resumed run continues it).
    pub fn new(path: PathBuf) -> RunLog {
        RunLog {
            path,
            lock: Mutex::new(()),
        }
    }

    /// Appends a line: `stage` did (or reused) `item` in `seconds`, with `details`.
    ///
    /// # Errors
    /// I/O errors naming the file.
    pub fn record(
        &self,
        stage: &str,
        item: &str,
        seconds: f64,
        reused: bool,
        details: serde_json::Value,
    ) -> anyhow::Result<()> {
        let _guard = self.lock.lock().map_err(|_| anyhow::anyhow!("log lock"))?;
        let line = serde_json::to_string(&Line {
            stage,
            item,
            seconds,
            reused,
            details,
        })?;
        if let Some(dir) = self.path.parent() {
            std::fs::create_dir_all(dir)?;
        }
        let mut file = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&self.path)
            .with_context(|| format!("opening {}", self.path.display()))?;
        // One write of the whole line: a kill leaves the file without it, never half of it.
        file.write_all(format!("{line}\n").as_bytes())
            .with_context(|| format!("writing {}", self.path.display()))
    }
}
