//! Scores files: `frame_i,frame_j,label,score` a line (label 1 for a revisit), with a header.
//! Scores are written with as many digits as needed to read back the same number.

use crate::evaluation::ScoredPair;
use crate::{Error, Result};
use std::path::Path;

/// The header line of a scores file.
pub const SCORES_HEADER: &str = "frame_i,frame_j,label,score";

/// The text of a scores file.
pub fn scores_to_csv(pairs: &[ScoredPair]) -> String {
    let mut text = format!("{SCORES_HEADER}\n");
    for p in pairs {
        text.push_str(&format!(
            "{},{},{},{}\n",
            p.i,
            p.j,
            u8::from(p.positive),
            p.score
        ));
    }
    text
}

/// Writes a scores file atomically (parent folders are created).
///
/// # Errors
/// [`Error::Graph`] wrapping the I/O error, naming the file.
pub fn write_scores(path: &Path, pairs: &[ScoredPair]) -> Result<()> {
    Ok(semgraph::write_atomic(
        path,
        scores_to_csv(pairs).as_bytes(),
    )?)
}

/// Parses the text of a scores file; `path` names it in errors.
///
/// # Errors
/// [`semgraph::Error::Parse`] naming the line: a missing header, a field that is not a number, a
/// label other than 0 or 1.
pub fn scores_from_csv(path: &Path, text: &str) -> Result<Vec<ScoredPair>> {
    let parse_error = |line: usize, reason: String| Error::parse(path.to_path_buf(), line, reason);
    let mut lines = text.lines().enumerate();
    match lines.next() {
        Some((_, header)) if header.trim() == SCORES_HEADER => {}
        _ => {
            return Err(parse_error(
                1,
                format!("expected the header `{SCORES_HEADER}`"),
            ));
        }
    }
    let mut pairs = Vec::new();
    for (n, line) in lines {
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        let parsed = match fields.as_slice() {
            [i, j, label, score] => (|| {
                let positive = match *label {
                    "1" => true,
                    "0" => false,
                    other => return Err(format!("label `{other}` is not 0 or 1")),
                };
                Ok(ScoredPair {
                    i: i.parse().map_err(|e| format!("frame `{i}`: {e}"))?,
                    j: j.parse().map_err(|e| format!("frame `{j}`: {e}"))?,
                    positive,
                    score: score.parse().map_err(|e| format!("score `{score}`: {e}"))?,
                })
            })(),
            _ => Err(format!("expected 4 fields, found {}", fields.len())),
        };
        pairs.push(parsed.map_err(|reason| parse_error(n + 1, reason))?);
    }
    Ok(pairs)
}

/// Reads a scores file.
///
/// # Errors
/// [`semgraph::Error::Io`] or [`semgraph::Error::Parse`], naming the file.
pub fn read_scores(path: &Path) -> Result<Vec<ScoredPair>> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    scores_from_csv(path, &text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scores_round_trip_exactly() {
        let pairs = vec![
            ScoredPair {
                i: 3,
                j: 1200,
                positive: true,
                score: 0.1 + 0.2,
            },
            ScoredPair {
                i: 0,
                j: 7,
                positive: false,
                score: 1e-300,
            },
        ];
        let text = scores_to_csv(&pairs);
        assert!(text.starts_with("frame_i,frame_j,label,score\n3,1200,1,0.30000000000000004\n"));
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s/scores.csv");
        write_scores(&path, &pairs).unwrap();
        assert_eq!(read_scores(&path).unwrap(), pairs);
    }

    #[test]
    fn malformed_lines_are_named() {
        let p = Path::new("scores.csv");
        let err = scores_from_csv(p, "frame_i,frame_j,label,score\n1,2,1,0.5\n1,2,2,0.5\n");
        assert_eq!(
            err.unwrap_err().to_string(),
            "scores.csv:3: label `2` is not 0 or 1"
        );
        let err = scores_from_csv(p, "1,2,1,0.5\n").unwrap_err();
        assert!(
            err.to_string()
                .starts_with("scores.csv:1: expected the header")
        );
        let err = scores_from_csv(p, "frame_i,frame_j,label,score\n1,2,1\n").unwrap_err();
        assert_eq!(err.to_string(), "scores.csv:2: expected 4 fields, found 3");
    }
}
