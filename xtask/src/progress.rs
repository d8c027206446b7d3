//! Progress bars shared by the subcommands.

use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::sync::Mutex;

/// A progress bar over `len` items; it hides itself when stderr is not a terminal.
pub fn bar(len: usize, what: &str) -> ProgressBar {
    let bar = ProgressBar::new(len as u64);
    let style = ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} ({eta})")
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> ");
    bar.set_style(style);
    bar.set_message(what.to_string());
    bar
}

/// One bar per stage of a multi-stage job, replaced when the stage changes; its
/// [`StageBars::update`] is a pipeline progress callback. Where stderr is not a terminal (a
/// CI log, `nohup`, a pipe) the bars hide themselves, and each stage prints one plain line
/// as it starts instead.
#[derive(Default)]
pub struct StageBars {
    current: Mutex<Option<(String, ProgressBar)>>,
}

impl StageBars {
    /// Shows `done` of `total` for `stage`.
    pub fn update(&self, stage: &str, done: usize, total: usize) {
        let Ok(mut current) = self.current.lock() else {
            return;
        };
        if current.as_ref().is_none_or(|(s, _)| s != stage) {
            if let Some((_, old)) = current.take() {
                old.finish_and_clear();
            }
            if !std::io::stderr().is_terminal() {
                eprintln!("{stage}: {total} to do");
            }
            *current = Some((stage.to_string(), bar(total, stage)));
        }
        if let Some((_, b)) = current.as_ref() {
            b.set_position(done as u64);
        }
    }

    /// Clears the last bar.
    pub fn finish(&self) {
        if let Ok(mut current) = self.current.lock()
            && let Some((_, b)) = current.take()
        {
            b.finish_and_clear();
        }
    }
}
