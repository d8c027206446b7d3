//! Retrieval files: `query,rank,candidate,score` a line (rank 1 is the best candidate), with
//! a header; scores with as many digits as needed to read back the same number.

use super::protocol::{Candidate, Retrieved};
use crate::{Error, Result};
use std::path::Path;

/// The header line of a retrieval file.
pub const RETRIEVED_HEADER: &str = "query,rank,candidate,score";

/// The text of a retrieval file.
pub fn retrieved_to_csv(retrieved: &[Retrieved]) -> String {
    let mut text = format!("{RETRIEVED_HEADER}\n");
    for r in retrieved {
        for (rank, c) in r.candidates.iter().enumerate() {
            text.push_str(&format!(
                "{},{},{},{}\n",
                r.query,
                rank + 1,
                c.frame,
                c.score
            ));
        }
    }
    text
}

/// Writes a retrieval file atomically (parent folders are created).
///
/// # Errors
/// [`Error::Graph`] wrapping the I/O error, naming the file.
pub fn write_retrieved(path: &Path, retrieved: &[Retrieved]) -> Result<()> {
    Ok(semgraph::write_atomic(
        path,
        retrieved_to_csv(retrieved).as_bytes(),
    )?)
}

/// Parses the text of a retrieval file; `path` names it in errors.
///
/// # Errors
/// [`semgraph::Error::Parse`] naming the line: a missing header, a field that is not a number,
/// ranks of a query that do not run 1, 2, ... on consecutive lines, candidates out of score order.
pub fn retrieved_from_csv(path: &Path, text: &str) -> Result<Vec<Retrieved>> {
    let parse_error = |line: usize, reason: String| Error::parse(path.to_path_buf(), line, reason);
    let mut lines = text.lines().enumerate();
    match lines.next() {
        Some((_, header)) if header.trim() == RETRIEVED_HEADER => {}
        _ => {
            return Err(parse_error(
                1,
                format!("expected the header `{RETRIEVED_HEADER}`"),
            ));
        }
    }
    let mut retrieved: Vec<Retrieved> = Vec::new();
    for (n, line) in lines {
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        let [query, rank, frame, score] = fields.as_slice() else {
            return Err(parse_error(
                n + 1,
                format!("expected 4 fields, found {}", fields.len()),
            ));
        };
        let number = |what: &str, s: &str| {
            s.parse::<usize>()
                .map_err(|e| parse_error(n + 1, format!("{what} `{s}`: {e}")))
        };
        let (query, rank, frame) = (
            number("query", query)?,
            number("rank", rank)?,
            number("candidate", frame)?,
        );
        let score: f64 = score
            .parse()
            .map_err(|e| parse_error(n + 1, format!("score `{score}`: {e}")))?;
        let candidate = Candidate { frame, score };
        match retrieved.last_mut() {
            Some(last) if last.query == query && rank == last.candidates.len() + 1 => {
                if last.candidates.last().is_some_and(|c| c.score < score) {
                    return Err(parse_error(
                        n + 1,
                        format!("query {query}: rank {rank} scores above rank {}", rank - 1),
                    ));
                }
                last.candidates.push(candidate);
            }
            _ if rank == 1 => retrieved.push(Retrieved {
                query,
                candidates: vec![candidate],
            }),
            _ => {
                return Err(parse_error(
                    n + 1,
                    format!(
                        "query {query}: rank {rank} does not follow its rank {}",
                        rank - 1
                    ),
                ));
            }
        }
    }
    Ok(retrieved)
}

/// Reads a retrieval file.
///
/// # Errors
/// [`semgraph::Error::Io`] or [`semgraph::Error::Parse`], naming the file.
pub fn read_retrieved(path: &Path) -> Result<Vec<Retrieved>> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    retrieved_from_csv(path, &text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn retrieval_files_round_trip_and_name_bad_lines() {
        let retrieved = vec![
            Retrieved {
                query: 60,
                candidates: vec![
                    Candidate {
                        frame: 3,
                        score: 0.1 + 0.2,
                    },
                    Candidate {
                        frame: 0,
                        score: 0.25,
                    },
                ],
            },
            Retrieved {
                query: 61,
                candidates: vec![Candidate {
                    frame: 4,
                    score: -1e-300,
                }],
            },
        ];
        let text = retrieved_to_csv(&retrieved);
        assert!(
            text.starts_with(
                "query,rank,candidate,score\n60,1,3,0.30000000000000004\n60,2,0,0.25\n"
            )
        );
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("r/00.csv");
        write_retrieved(&path, &retrieved).unwrap();
        assert_eq!(read_retrieved(&path).unwrap(), retrieved);

        let p = Path::new("00.csv");
        let bad = |body: &str| {
            retrieved_from_csv(p, &format!("{RETRIEVED_HEADER}\n{body}"))
                .unwrap_err()
                .to_string()
        };
        assert_eq!(
            bad("60,2,3,0.5\n"),
            "00.csv:2: query 60: rank 2 does not follow its rank 1"
        );
        assert_eq!(
            bad("60,1,3,0.5\n60,2,4,0.6\n"),
            "00.csv:3: query 60: rank 2 scores above rank 1"
        );
        assert_eq!(
            bad("60,1,x,0.5\n").split(':').take(3).collect::<Vec<_>>(),
            ["00.csv", "2", " candidate `x`"]
        );
        assert!(retrieved_from_csv(p, "60,1,3,0.5\n").is_err());
    }
}
