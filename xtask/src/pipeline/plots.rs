//! `OUT/plots/`: the precision-recall curves of every method of table 1 on each test
//! sequence, as PNG and SVG, under both protocols, with the chance level.

use super::measured::{Measured, Protocol};
use semeval::PrFigure;
use std::path::Path;

/// Writes `plots/<sequence>.{png,svg}` and `plots/<sequence>-revisits.{png,svg}` with the
/// curves of `rows` (legend name, method id) that were measured.
///
/// # Errors
/// Plotting and I/O errors naming the file.
pub fn write_plots(
    out: &Path,
    measured: &Measured,
    rows: &[(String, String)],
) -> anyhow::Result<()> {
    for sequence in &measured.sequences {
        for (protocol, suffix, what) in [
            (Protocol::Standard, "", "all listed pairs"),
            (Protocol::RevisitsOnly, "-revisits", "revisits only"),
        ] {
            let mut figure = PrFigure::new(&format!("sequence {sequence}, {what}"));
            for (name, method) in rows {
                if let Some(curve) = measured.curve(method, sequence, protocol) {
                    figure.push(name, curve);
                }
            }
            if figure.series.is_empty() {
                continue;
            }
            figure.chance_precision = rows.iter().find_map(|(_, m)| {
                Some(
                    measured
                        .evaluation(m, sequence, protocol)?
                        .chance
                        .positive_share,
                )
            });
            figure.write_png_and_svg(&out.join("plots").join(format!("{sequence}{suffix}")))?;
        }
    }
    Ok(())
}
