//! `OUT/plots/`: the precision-recall curves of every method of table 1 on each test
//! sequence, as PNG and SVG, under every protocol, with the chance level.

use super::measured::{Measured, Protocol};
use super::measured_retrieval::RetrievalMeasured;
use semeval::PrFigure;
use std::path::Path;

/// Writes `plots/<sequence>.{png,svg}`, `plots/<sequence>-revisits`, `-ssc` and
/// `-retrieval` with the curves of `rows` (legend name, method id) that were measured.
///
/// # Errors
/// Plotting and I/O errors naming the file.
pub fn write_plots(
    out: &Path,
    measured: &Measured,
    retrieval: &RetrievalMeasured,
    rows: &[(String, String)],
) -> anyhow::Result<()> {
    for sequence in &retrieval.sequences {
        let mut figure = PrFigure::new(&format!("sequence {sequence}, retrieval (top candidate)"));
        for (name, method) in rows {
            if let Some(cell) = retrieval.get(method, sequence) {
                figure.push(name, cell.curve.clone());
            }
        }
        if figure.series.is_empty() {
            continue;
        }
        figure.chance_precision = retrieval.any(sequence).map(|c| c.strict.chance.precision);
        figure.write_png_and_svg(&out.join("plots").join(format!("{sequence}-retrieval")))?;
    }
    for sequence in &measured.sequences {
        for (protocol, suffix, what) in [
            (Protocol::Standard, "", "all listed pairs"),
            (Protocol::RevisitsOnly, "-revisits", "revisits only"),
            (Protocol::Ssc, "-ssc", "SSC's pairs"),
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
