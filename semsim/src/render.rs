//! A bird's-eye view of a labelled scan as a PNG, coloured by the SemanticKITTI colour map.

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

/// Renders the points `xyz` (sensor frame, x forward drawn up, y left drawn left) with
/// their labels as a PNG file's bytes; higher points are drawn over lower ones.
///
/// ```
/// use semgraph::Label;
/// let png = semsim::render_bev(&[[1.0, 2.0, 0.0]], &[Label::new(10, 1)], &Default::default());
/// assert_eq!(&png[1..4], b"PNG");
/// ```
pub fn render_bev(xyz: &[[f32; 3]], labels: &[Label], options: &BevOptions) -> Vec<u8> {
    let size = options.size.max(1);
    let scale = size as f32 / (2.0 * options.half_extent.max(1e-3));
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

/// A minimal PNG encoder: 8-bit palette, stored (uncompressed) deflate blocks.
fn encode_png_indexed(width: usize, height: usize, palette: &[[u8; 3]], pixels: &[u8]) -> Vec<u8> {
    let mut raw = Vec::with_capacity((width + 1) * height);
    for row in pixels.chunks(width) {
        raw.push(0); // filter: none
        raw.extend_from_slice(row);
    }
    let mut zlib = vec![0x78, 0x01];
    let mut blocks = raw.chunks(65_535).peekable();
    if blocks.peek().is_none() {
        zlib.extend_from_slice(&[1, 0, 0, 0xff, 0xff]);
    }
    while let Some(block) = blocks.next() {
        zlib.push(u8::from(blocks.peek().is_none()));
        let len = block.len() as u16;
        zlib.extend_from_slice(&len.to_le_bytes());
        zlib.extend_from_slice(&(!len).to_le_bytes());
        zlib.extend_from_slice(block);
    }
    zlib.extend_from_slice(&adler32(&raw).to_be_bytes());

    let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
    let mut ihdr = Vec::new();
    ihdr.extend_from_slice(&(width as u32).to_be_bytes());
    ihdr.extend_from_slice(&(height as u32).to_be_bytes());
    ihdr.extend_from_slice(&[8, 3, 0, 0, 0]);
    chunk(&mut png, b"IHDR", &ihdr);
    let plte: Vec<u8> = palette.iter().flatten().copied().collect();
    chunk(&mut png, b"PLTE", &plte);
    chunk(&mut png, b"IDAT", &zlib);
    chunk(&mut png, b"IEND", &[]);
    png
}

fn chunk(png: &mut Vec<u8>, kind: &[u8; 4], data: &[u8]) {
    png.extend_from_slice(&(data.len() as u32).to_be_bytes());
    let start = png.len();
    png.extend_from_slice(kind);
    png.extend_from_slice(data);
    let crc = crc32(&png[start..]);
    png.extend_from_slice(&crc.to_be_bytes());
}

fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in bytes {
        crc ^= u32::from(b);
        for _ in 0..8 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ 0xedb8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

fn adler32(bytes: &[u8]) -> u32 {
    let (mut a, mut b) = (1u32, 0u32);
    for chunk in bytes.chunks(5552) {
        for &x in chunk {
            a += u32::from(x);
            b += a;
        }
        a %= 65_521;
        b %= 65_521;
    }
    (b << 16) | a
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checksums_match_known_values() {
        assert_eq!(crc32(b"123456789"), 0xcbf4_3926);
        assert_eq!(adler32(b"Wikipedia"), 0x11e6_0398);
    }

    #[test]
    fn png_has_the_requested_size() {
        let png = render_bev(
            &[[0.0, 0.0, 0.0], [10.0, -5.0, 1.0]],
            &[Label::new(40, 0), Label::new(10, 1)],
            &BevOptions {
                size: 300,
                half_extent: 20.0,
            },
        );
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
        assert_eq!(&png[16..24], &[0, 0, 1, 44, 0, 0, 1, 44]);
        assert!(png.len() > 300 * 301);
    }
}
