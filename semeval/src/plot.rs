//! Precision-recall figures, one per test sequence with every method's curve, as PNG and
//! SVG (plotters, headless, with the bundled DejaVu Sans font).

use crate::precision_recall::PrCurve;
use crate::{Error, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// DejaVu Sans (see `fonts/LICENSE-DejaVu.txt`).
const FONT: &[u8] = include_bytes!("../fonts/DejaVuSans.ttf");

/// The family name the figures ask for.
const FAMILY: &str = "sans-serif";

/// Line colours, one per method in order (cycled beyond eight).
const PALETTE: [RGBColor; 8] = [
    RGBColor(214, 39, 40),
    RGBColor(31, 119, 180),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

/// One method's curve in a figure.
#[derive(Clone, Debug, PartialEq)]
pub struct PrSeries {
    /// Legend label, e.g. `Ours`.
    pub name: String,
    /// The curve.
    pub curve: PrCurve,
}

/// A precision-recall figure: every method's curve on one sequence.
#[derive(Clone, Debug, PartialEq)]
pub struct PrFigure {
    /// Caption, e.g. `KITTI 08`.
    pub title: String,
    /// The curves, drawn and listed in the legend in this order.
    pub series: Vec<PrSeries>,
    /// Revisit share of the pairs: drawn as the chance level (the precision of a constant
    /// score), when given.
    pub chance_precision: Option<f64>,
    /// Image size in pixels.
    pub size: (u32, u32),
}

impl PrFigure {
    /// An empty 800 x 600 figure.
    pub fn new(title: &str) -> PrFigure {
        PrFigure {
            title: title.to_string(),
            series: Vec::new(),
            chance_precision: None,
            size: (800, 600),
        }
    }

    /// Adds a method's curve.
    pub fn push(&mut self, name: &str, curve: PrCurve) {
        self.series.push(PrSeries {
            name: name.to_string(),
            curve,
        });
    }

    /// Writes the figure as SVG (atomically).
    ///
    /// # Errors
    /// [`Error::Plot`] naming the file when drawing fails; I/O errors naming it.
    pub fn write_svg(&self, path: &Path) -> Result<()> {
        let mut svg = String::new();
        {
            let root = SVGBackend::with_string(&mut svg, self.size).into_drawing_area();
            self.draw(root).map_err(|reason| plot_error(path, reason))?;
        }
        Ok(semgraph::write_atomic(path, svg.as_bytes())?)
    }

    /// Writes the figure as PNG (atomically: drawn and encoded in memory).
    ///
    /// # Errors
    /// [`Error::Plot`] naming the file when drawing or encoding fails; I/O errors naming it.
    pub fn write_png(&self, path: &Path) -> Result<()> {
        let (width, height) = self.size;
        let mut rgb = vec![0u8; width as usize * height as usize * 3];
        {
            let root = BitMapBackend::with_buffer(&mut rgb, self.size).into_drawing_area();
            self.draw(root).map_err(|reason| plot_error(path, reason))?;
        }
        let mut png_bytes = Vec::new();
        let mut encoder = png::Encoder::new(&mut png_bytes, width, height);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        encoder
            .write_header()
            .and_then(|mut writer| writer.write_image_data(&rgb))
            .map_err(|e| plot_error(path, format!("PNG encoding: {e}")))?;
        Ok(semgraph::write_atomic(path, &png_bytes)?)
    }

    /// Writes `STEM.png` and `STEM.svg`; returns their paths.
    ///
    /// # Errors
    /// As [`PrFigure::write_png`] and [`PrFigure::write_svg`].
    pub fn write_png_and_svg(&self, stem: &Path) -> Result<(PathBuf, PathBuf)> {
        let (png, svg) = (stem.with_extension("png"), stem.with_extension("svg"));
        self.write_png(&png)?;
        self.write_svg(&svg)?;
        Ok((png, svg))
    }

    /// Draws the figure: recall on x, precision on y, both 0 to 1, one line per method with
    /// its max F1 in the legend, the chance level dashed.
    fn draw<DB: DrawingBackend>(
        &self,
        root: DrawingArea<DB, Shift>,
    ) -> std::result::Result<(), String> {
        register_font()?;
        let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        root.fill(&WHITE).map_err(err)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(&self.title, (FAMILY, 26))
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..1.0f64, 0.0..1.02f64)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("Recall")
            .y_desc("Precision")
            .axis_desc_style((FAMILY, 18))
            .label_style((FAMILY, 14))
            .draw()
            .map_err(err)?;
        for (k, series) in self.series.iter().enumerate() {
            let colour = PALETTE[k % PALETTE.len()];
            let points = series.curve.points.iter().map(|p| (p.recall, p.precision));
            chart
                .draw_series(LineSeries::new(points, colour.stroke_width(2)))
                .map_err(err)?
                .label(format!(
                    "{} (max F1 {:.3})",
                    series.name,
                    series.curve.max_f1()
                ))
                .legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 20, y)], colour.stroke_width(2))
                });
        }
        if let Some(p) = self.chance_precision {
            let dashes = DashedLineSeries::new([(0.0, p), (1.0, p)], 6, 4, BLACK.stroke_width(1));
            chart
                .draw_series(dashes)
                .map_err(err)?
                .label(format!("chance (precision {p:.3})"))
                .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLACK));
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerLeft)
            .label_font((FAMILY, 15))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(err)?;
        root.present().map_err(err)
    }
}

/// Registers the bundled font once per process.
fn register_font() -> std::result::Result<(), String> {
    static REGISTERED: OnceLock<std::result::Result<(), String>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            plotters::style::register_font(FAMILY, FontStyle::Normal, FONT)
                .map_err(|_| "the bundled font could not be read".to_string())
        })
        .clone()
}

/// A drawing error naming the figure file.
fn plot_error(path: &Path, reason: String) -> Error {
    Error::Plot {
        path: path.to_path_buf(),
        reason,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn figure() -> PrFigure {
        let mut figure = PrFigure::new("KITTI 08 (simulated)");
        let labels = [true, false, true, true, false, false, true, false];
        figure.push(
            "Ours",
            PrCurve::new(&[0.9, 0.1, 0.8, 0.7, 0.3, 0.6, 0.5, 0.2], &labels),
        );
        figure.push(
            "Scan Context",
            PrCurve::new(&[0.4, 0.5, 0.6, 0.3, 0.7, 0.2, 0.8, 0.1], &labels),
        );
        figure.chance_precision = Some(0.5);
        figure
    }

    #[test]
    fn png_and_svg_are_valid_and_carry_the_legend() {
        let dir = tempfile::tempdir().unwrap();
        let (png, svg) = figure()
            .write_png_and_svg(&dir.path().join("plots/08"))
            .unwrap();
        let bytes = std::fs::read(&png).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
        // The IHDR chunk: width and height, big-endian.
        assert_eq!(&bytes[12..16], b"IHDR");
        assert_eq!(u32::from_be_bytes(bytes[16..20].try_into().unwrap()), 800);
        assert_eq!(u32::from_be_bytes(bytes[20..24].try_into().unwrap()), 600);
        assert!(bytes.len() > 10_000, "{} bytes", bytes.len());
        // Decoded: the first method's red curve is drawn.
        let mut reader = png::Decoder::new(std::io::Cursor::new(&bytes))
            .read_info()
            .unwrap();
        let mut pixels = vec![0; reader.output_buffer_size()];
        reader.next_frame(&mut pixels).unwrap();
        let red = pixels
            .chunks_exact(3)
            .filter(|p| p == &[214, 39, 40])
            .count();
        assert!(red > 500, "{red} pixels of the first curve's colour");

        let text = std::fs::read_to_string(&svg).unwrap();
        let doc = roxmltree::Document::parse(&text).unwrap();
        assert_eq!(doc.root_element().tag_name().name(), "svg");
        let texts: Vec<&str> = doc
            .descendants()
            .filter(|n| n.has_tag_name("text"))
            .filter_map(|n| n.text().map(str::trim))
            .collect();
        for wanted in [
            "Ours (max F1 0.889)",
            "Scan Context (max F1 0.800)",
            "chance (precision 0.500)",
            "Recall",
            "Precision",
            "KITTI 08 (simulated)",
        ] {
            assert!(texts.contains(&wanted), "{wanted} not in {texts:?}");
        }
        // Nothing but the two figures was left in the folder.
        let names: Vec<_> = std::fs::read_dir(dir.path().join("plots"))
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 2, "{names:?}");
    }
}
