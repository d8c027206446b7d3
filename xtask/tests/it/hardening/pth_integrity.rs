//! Defect 2: a `.pth` whose tensor records were damaged (40 bits flipped in
//! `archive/data/19` and `archive/data/4` of `slc_fusion_best.pth`) loaded and scored,
//! exit 0, with scores off by up to 0.99999: burn-store checks `data.pkl`'s CRC-32 but
//! reads the tensor records in ranges, unchecked. Weights that are NaN loaded too. Now
//! every record is checked against its CRC, and every loaded value must be finite, the
//! tensor named.

use super::{Scratch, args, pairs_json, refused, shared_checkpoint};
use std::io::Read;
use std::path::Path;

/// Where a record of the zip archive `bytes` is: its data's offset and length, and the
/// offsets of its CRC-32 in the local and the central header.
fn record_at(bytes: &[u8], name: &str) -> (usize, usize, usize, usize) {
    let mut archive = zip::ZipArchive::new(std::io::Cursor::new(bytes)).unwrap();
    let mut record = archive.by_name(name).unwrap();
    let mut data = Vec::new();
    record.read_to_end(&mut data).unwrap();
    let start = record.data_start().unwrap() as usize;
    let local = record.header_start() as usize + 14;
    let central = record.central_header_start() as usize + 16;
    (start, data.len(), local, central)
}

/// `score` of one small pair with `checkpoint`, into `out`.
fn score(sc: &Scratch, checkpoint: &Path, out: &Path) -> Vec<String> {
    let pairs = sc.file(
        "pairs.json",
        pairs_json(r#""nodes": [0], "centers": [[1, 2, 3]]"#),
    );
    let mut a = args(&["score", "--model", "slc", "--checkpoint"]);
    a.extend(args(&[
        &super::s(checkpoint),
        "--pairs",
        &pairs,
        "--out",
        &super::s(out),
    ]));
    a
}

#[test]
fn a_record_with_flipped_bits_fails_its_crc() {
    let Some(released) = shared_checkpoint("slc_fusion_best.pth") else {
        return;
    };
    let sc = Scratch::new();
    let mut bytes = std::fs::read(&released).unwrap();
    for name in ["archive/data/19", "archive/data/4"] {
        let (start, len, _, _) = record_at(&bytes, name);
        for bit in 0..20 {
            bytes[start + (bit * 7) % len] ^= 1 << (bit % 8);
        }
    }
    let damaged = sc.path("damaged.pth");
    std::fs::write(&damaged, &bytes).unwrap();
    let out = sc.path("scores.json");
    refused(
        &score(&sc, &damaged, &out),
        &["damaged.pth", "archive/data/", "CRC"],
        &out,
    );
}

#[test]
fn a_nan_weight_with_a_valid_crc_is_refused_naming_the_tensor() {
    let Some(released) = shared_checkpoint("slc_fusion_best.pth") else {
        return;
    };
    let sc = Scratch::new();
    let mut bytes = std::fs::read(&released).unwrap();
    let (start, len, local, central) = record_at(&bytes, "archive/data/1");
    bytes[start..start + 4].copy_from_slice(&f32::NAN.to_le_bytes());
    let crc = crc32fast::hash(&bytes[start..start + len]).to_le_bytes();
    bytes[local..local + 4].copy_from_slice(&crc);
    bytes[central..central + 4].copy_from_slice(&crc);
    let forged = sc.path("nan.pth");
    std::fs::write(&forged, &bytes).unwrap();
    let out = sc.path("scores.json");
    // archive/data/1 is the pooling attention's input bias.
    let key = "key `attention.attention_layer.in_proj_bias`";
    refused(
        &score(&sc, &forged, &out),
        &["nan.pth", key, "not finite"],
        &out,
    );
    // The released file itself passes both checks.
    super::succeeds(&score(&sc, &released, &out));
}
