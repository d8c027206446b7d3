//! Scores a loop detector of your own under each protocol: SG_PR-style pair lists, SSC's
//! true-revisit pairs, and online retrieval, each beside its chance level, with a PR figure.
//!
//! The detector here is a stand-in (a noisy function of the true distance between two
//! places) on a drive twice round a block, the second time the other way round; a real one
//! writes the same `frame_i,frame_j,label,score` CSV from its own scores.
//!
//! `cargo run -p semeval --example score_your_detector [OUT]` (default: a temporary folder).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use semeval::retrieval::{RetrievalEvaluation, RetrievalProtocol};
use semeval::{Evaluation, PrFigure, ScoredPair, read_scores, write_scores};
use semgraph::math::Iso3;
use semgraph::pairs::{PairGeneration, generate_pairs, protocol_distance};

/// Camera-frame poses (x right, z forward: the protocols measure distance in the x-z plane)
/// one metre apart round a 90 m x 60 m block, twice, the second lap reversed and 2 m aside.
fn drive() -> Vec<Iso3> {
    let corners = [
        (0.0, 0.0),
        (90.0, 0.0),
        (90.0, 60.0),
        (0.0, 60.0),
        (0.0, 0.0),
    ];
    let mut lap = Vec::new();
    for w in corners.windows(2) {
        let ((x0, z0), (x1, z1)): ((f64, f64), (f64, f64)) = (w[0], w[1]);
        let steps = (x1 - x0).abs().max((z1 - z0).abs()) as usize;
        for s in 0..steps {
            let t = s as f64 / steps as f64;
            lap.push((x0 + t * (x1 - x0), z0 + t * (z1 - z0)));
        }
    }
    let second = lap.iter().rev().map(|&(x, z)| (x + 2.0, z + 2.0));
    lap.iter()
        .copied()
        .chain(second)
        .map(|(x, z)| Iso3::translation(x, 0.0, z))
        .collect()
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let temporary = tempfile::tempdir()?;
    let out = std::env::args()
        .nth(1)
        .map_or_else(|| temporary.path().to_path_buf(), Into::into);
    let poses = drive();
    let frames: Vec<usize> = (0..poses.len()).collect();
    // The stand-in detector: high for nearby places, with noise that no threshold cuts cleanly.
    let score = |i: usize, j: usize| {
        let mut rng = ChaCha8Rng::seed_from_u64((i * 100_003 + j) as u64);
        let d = protocol_distance(&poses[i], &poses[j]);
        (-d / 8.0).exp() + 0.9 * rng.random::<f64>()
    };

    let mut figure = PrFigure::new("a stand-in detector");
    for (name, generation) in [
        ("sg_pr-style lists", PairGeneration::default()),
        ("ssc pairs", PairGeneration::ssc(0)),
    ] {
        let set = generate_pairs(&poses, &generation);
        // What your detector writes: one scored pair per line.
        let scored: Vec<ScoredPair> = set
            .pairs
            .iter()
            .map(|p| ScoredPair {
                i: p.i,
                j: p.j,
                positive: p.positive,
                score: score(p.i, p.j),
            })
            .collect();
        let csv = out.join(format!("{}.csv", name.replace(' ', "_")));
        write_scores(&csv, &scored)?;
        // ... and what scores it.
        let pairs = read_scores(&csv)?;
        let e = Evaluation::new(name, &pairs)?;
        println!(
            "{name}: {} revisits, {} non-revisits; max F1 {:.3} (chance {:.3}), EP {:.3}, \
             recall at precision 1 {:.3}",
            e.positives,
            e.negatives,
            e.max_f1,
            e.chance.max_f1,
            e.extended_precision,
            e.recall_at_full_precision
        );
        figure.push(name, Evaluation::curve(&pairs));
    }

    // Online retrieval: every scan queries the scans at least 50 frames back; its best
    // candidate counts.
    let protocol = RetrievalProtocol::default();
    let retrieved = protocol.retrieve("drive", &frames, |query, stored| {
        Ok(stored.iter().map(|&j| score(query, j)).collect())
    })?;
    let r = RetrievalEvaluation::new("drive", &retrieved, &frames, &poses, &protocol)?;
    println!(
        "retrieval: {} queries, {} revisit queries; max F1 {:.3} (chance {:.3}), recall@1 {:.3} \
         (chance {:.3}), recall at precision 1 {:.3}",
        r.queries,
        r.revisit_queries,
        r.max_f1,
        r.chance.max_f1,
        r.recall_at(1),
        r.chance.recall_at_k[0],
        r.recall_at_full_precision
    );
    figure.push(
        "retrieval",
        RetrievalEvaluation::curve("drive", &retrieved, &frames, &poses, &protocol)?,
    );
    let (png, svg) = figure.write_png_and_svg(&out.join("pr"))?;
    println!("PR curves: {} and {}", png.display(), svg.display());
    Ok(())
}
