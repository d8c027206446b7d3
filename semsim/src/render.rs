//! A bird's-eye view of a labelled scan as a PNG, coloured by the SemanticKITTI colour map.

use crate::{Error, Result};
use semgraph::Label;

/// Options of [`render_bev`].
#[derive(Clone, Debug, PartialEq)]
pub struct BevOptions {
    /// Image side in pixels.
    pub size: usize,
    /// Half the side of the square shown, in metres around the sensor.
    pub half_extent: f32,
}

impl Default for BevOptions {
    fn default() -> Self {
        BevOptions {
            size: 800,
            half_extent: 50.0,
        }
    }
}

/// The SemanticKITTI colour (RGB) of a raw class id, as in `semantic-kitti.yaml`.
pub fn semantic_kitti_colour(raw: u16) -> [u8; 3] {
    // semantic-kitti.yaml lists BGR; these are RGB.
    match raw {
        1 => [255, 0, 0],
        10 | 252 => [100, 150, 245],
        11 => [100, 230, 245],
        13 | 257 => [100, 80, 250],
        15 => [30, 60, 150],
        16 | 256 => [0, 0, 255],
        18 | 258 => [80, 30, 180],
        20 | 259 => [0, 0, 255],
        30 | 254 => [255, 30, 30],
        31 | 253 => [255, 40, 200],
        32 | 255 => [150, 30, 90],
        40 => [255, 0, 255],
        44 => [255, 150, 255],
        48 => [75, 0, 75],
        49 => [175, 0, 75],
        50 => [255, 200, 0],
        51 => [255, 120, 50],
        52 => [255, 150, 0],
        60 => [150, 255, 170],
        70 => [0, 175, 0],
        71 => [135, 60, 0],
        72 => [150, 240, 80],
        80 => [255, 240, 150],
        81 => [255, 0, 0],
        99 => [50, 255, 255],
        _ => [0, 0, 0],
    }
}

/// The largest image side [`render_bev`] draws, in pixels (a 256 MiB image).
pub const MAX_BEV_SIDE: usize = 16_384;

/// Renders the points `xyz` (sensor frame, x forward drawn up, y left drawn left) with
/// their labels as a PNG file's bytes; higher points are drawn over lower ones.
///
/// ```
/// use semgraph::Label;
/// let png = semsim::render_bev(&[[1.0, 2.0, 0.0]], &[Label::new(10, 1)], &Default::default())?;
/// assert_eq!(&png[1..4], b"PNG");
/// # Ok::<(), semsim::Error>(())
/// ```
///
/// # Errors
/// [`Error::Config`] for a side of 0 or above [`MAX_BEV_SIDE`] pixels, an extent that is
/// not a finite number above 0, or when the PNG encoder refuses the image.
pub fn render_bev(xyz: &[[f32; 3]], labels: &[Label], options: &BevOptions) -> Result<Vec<u8>> {
    let size = options.size;
    if !(1..=MAX_BEV_SIDE).contains(&size) {
        return Err(Error::config(
            "bird's-eye view",
            format!("{size} pixels a side, must be 1 to {MAX_BEV_SIDE}"),
        ));
    }
    let extent = options.half_extent;
    if !(extent.is_finite() && extent > 0.0) {
        return Err(Error::config(
            "bird's-eye view",
            format!("an extent of {extent} m, must be a finite number above 0"),
        ));
    }
    let scale = size as f32 / (2.0 * extent);
    let mut palette: Vec<[u8; 3]> = vec![[0, 0, 0]];
    let mut index_of = std::collections::HashMap::new();
    let mut pixels = vec![0u8; size * size];
    let mut order: Vec<usize> = (0..xyz.len().min(labels.len())).collect();
    order.sort_by(|&a, &b| xyz[a][2].total_cmp(&xyz[b][2]));
    for i in order {
        let [x, y, _] = xyz[i];
        let col = ((options.half_extent - y) * scale).floor();
        let row = ((options.half_extent - x) * scale).floor();
        if !(0.0..size as f32).contains(&col) || !(0.0..size as f32).contains(&row) {
            continue;
        }
        let colour = semantic_kitti_colour(labels[i].semantic());
        let next = palette.len();
        let idx = *index_of.entry(colour).or_insert_with(|| {
            palette.push(colour);
            next
        });
        if idx < 256 {
            pixels[row as usize * size + col as usize] = idx as u8;
        }
    }
    palette.truncate(256);
    encode_png_indexed(size, size, &palette, &pixels)
}

/// An 8-bit palette PNG of `pixels` (row-major palette indices).
///
/// # Errors
/// [`Error::Config`] when the encoder refuses the image.
fn encode_png_indexed(
    width: usize,
    height: usize,
    palette: &[[u8; 3]],
    pixels: &[u8],
) -> Result<Vec<u8>> {
    let refused = |e: png::EncodingError| Error::config("bird's-eye PNG", e.to_string());
    let side =
        |n: usize| u32::try_from(n).map_err(|e| Error::config("bird's-eye PNG", e.to_string()));
    let mut bytes = Vec::new();
    let mut encoder = png::Encoder::new(&mut bytes, side(width)?, side(height)?);
    encoder.set_color(png::ColorType::Indexed);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.set_palette(palette.iter().flatten().copied().collect::<Vec<u8>>());
    let mut writer = encoder.write_header().map_err(refused)?;
    writer.write_image_data(pixels).map_err(refused)?;
    writer.finish().map_err(refused)?;
    Ok(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn png_has_the_requested_size() {
        let png = render_bev(
            &[[0.0, 0.0, 0.0], [10.0, -5.0, 1.0]],
            &[Label::new(40, 0), Label::new(10, 1)],
            &BevOptions {
                size: 300,
                half_extent: 20.0,
            },
        )
        .unwrap();
        // Decoded: 300 x 300, black but for the two points in their classes' colours.
        let mut reader = png::Decoder::new(std::io::Cursor::new(&png))
            .read_info()
            .unwrap();
        assert_eq!((reader.info().width, reader.info().height), (300, 300));
        let palette = reader.info().palette.as_ref().unwrap().to_vec();
        let mut indices = vec![0; reader.output_buffer_size()];
        reader.next_frame(&mut indices).unwrap();
        let colour = |row: usize, col: usize| {
            let i = usize::from(indices[row * 300 + col]);
            [palette[3 * i], palette[3 * i + 1], palette[3 * i + 2]]
        };
        // x forward drawn up, y left drawn left, 7.5 pixels a metre from the centre.
        assert_eq!(colour(150, 150), semantic_kitti_colour(40));
        assert_eq!(colour(75, 187), semantic_kitti_colour(10));
        let drawn = indices.iter().filter(|&&i| i != 0).count();
        assert_eq!(drawn, 2);
    }
}
