//! The progress of a training run: an indicatif bar over the steps, a line per epoch.

use crate::progress::bar;
use indicatif::ProgressBar;
use semgat::training::Progress;

/// The progress bar over a run's steps, with a line per finished epoch.
#[derive(Default)]
pub struct Shown {
    bar: Option<ProgressBar>,
    last_f1: Option<f64>,
}

impl Shown {
    /// Shows one event.
    pub fn show(&mut self, progress: &Progress) {
        match *progress {
            Progress::Start {
                first_epoch,
                epochs,
                steps,
            } => {
                let total = (epochs + 1).saturating_sub(first_epoch) * steps;
                self.bar = Some(bar(total, &format!("epoch {first_epoch}/{epochs}")));
            }
            Progress::Step(s) => {
                if let Some(bar) = &self.bar {
                    let f1 = self.last_f1.map_or("-".into(), |f| format!("{f:.3}"));
                    bar.set_message(format!(
                        "epoch {} step {}/{} loss {:.4} {:.0} pairs/s val max F1 {f1}",
                        s.epoch, s.step, s.steps, s.loss, s.pairs_per_second
                    ));
                    bar.inc(1);
                }
            }
            Progress::Epoch { report, best } => {
                self.last_f1 = report.validation.map(|v| v.max_f1);
                let line = format!(
                    "epoch {}: loss {:.4}, validation max F1 {:.3} AP {:.3}, {:.1} pairs/s, {:.0} s{}",
                    report.epoch,
                    report.mean_loss,
                    report.validation.map_or(f64::NAN, |v| v.max_f1),
                    report.validation.map_or(f64::NAN, |v| v.average_precision),
                    report.pairs_per_second,
                    report.seconds,
                    if best.is_some_and(|b| b.epoch == report.epoch) {
                        " (best)"
                    } else {
                        ""
                    }
                );
                match &self.bar {
                    Some(bar) if !bar.is_hidden() => bar.println(line),
                    _ => eprintln!("{line}"),
                }
            }
        }
    }

    /// Clears the bar.
    pub fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}
