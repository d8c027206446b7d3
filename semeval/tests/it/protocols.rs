//! The two true-loop protocols on a drive whose metrics are known in closed form: two laps
//! of a square block of 100 m sides, a frame every 4 m, so that every frame of the second
//! lap revisits its twin of the first (100 frames back, 0 m) and no other frame is within
//! 3 m of it.

use semeval::retrieval::{RetrievalEvaluation, RetrievalProtocol};
use semeval::{Evaluation, ScoredPair};
use semgraph::math::Iso3;
use semgraph::pairs::{PairGeneration, generate_pairs, protocol_distance};

fn two_laps() -> Vec<Iso3> {
    (0..200)
        .map(|k| {
            let s = 4.0 * (k % 100) as f64;
            let (x, z) = match (s / 100.0) as usize {
                0 => (s, 0.0),
                1 => (100.0, s - 100.0),
                2 => (300.0 - s, 100.0),
                _ => (0.0, 400.0 - s),
            };
            Iso3::translation(x, 1.5, z)
        })
        .collect()
}

/// A detector that knows the poses: `exp(-distance)`.
fn oracle(poses: &[Iso3], i: usize, j: usize) -> f64 {
    (-protocol_distance(&poses[i], &poses[j])).exp()
}

#[test]
fn the_ssc_pairs_of_two_laps_are_the_twins_and_a_hundred_times_as_many_negatives() {
    let poses = two_laps();
    let set = generate_pairs(&poses, &PairGeneration::ssc(1));
    let twins: Vec<(usize, usize)> = (0..100).map(|k| (k, k + 100)).collect();
    let revisits: Vec<(usize, usize)> = set
        .pairs
        .iter()
        .filter(|p| p.positive)
        .map(|p| (p.i, p.j))
        .collect();
    assert_eq!(revisits, twins);
    assert_eq!(set.negatives(), 10_000);
    let score = |f: &dyn Fn(usize, usize) -> f64| -> Evaluation {
        let scored: Vec<ScoredPair> = set
            .pairs
            .iter()
            .map(|p| ScoredPair {
                i: p.i,
                j: p.j,
                positive: p.positive,
                score: f(p.i, p.j),
            })
            .collect();
        Evaluation::new("two laps", &scored).unwrap()
    };
    // The oracle ranks every revisit first: max F1, recall at precision 1 and EP all 1.
    let perfect = score(&|i, j| oracle(&poses, i, j));
    assert_eq!(
        (
            perfect.max_f1,
            perfect.recall_at_full_precision,
            perfect.extended_precision
        ),
        (1.0, 1.0, 1.0)
    );
    // A constant score: the chance level, p = 1/101, max F1 2p / (1 + p) = 1/51, EP 1/202.
    let constant = score(&|_, _| 0.5);
    assert!((constant.max_f1 - 1.0 / 51.0).abs() < 1e-12, "{constant:?}");
    assert!((constant.chance.max_f1 - 1.0 / 51.0).abs() < 1e-12);
    assert!((constant.extended_precision - 1.0 / 202.0).abs() < 1e-12);
    // The oracle's order reversed for the second half of the twins: half the revisits
    // below every non-revisit. Max F1 at recall 1/2 and precision 1: 2/3.
    let half = score(&|i, j| {
        if j >= 150 && j - i == 100 {
            -1.0
        } else {
            oracle(&poses, i, j)
        }
    });
    assert!((half.max_f1 - 2.0 / 3.0).abs() < 1e-12, "{half:?}");
    assert!((half.extended_precision - 0.75).abs() < 1e-12);
}

#[test]
fn a_retrieval_run_over_two_laps_has_its_closed_form_metrics() {
    let poses = two_laps();
    let frames: Vec<usize> = (0..200).collect();
    let protocol = RetrievalProtocol::default();
    let run = |f: &(dyn Fn(usize, usize) -> f64 + Sync)| {
        let retrieved = protocol
            .retrieve("two laps", &frames, |q, stored| {
                Ok(stored.iter().map(|&j| f(q, j)).collect())
            })
            .unwrap();
        RetrievalEvaluation::new("two laps", &retrieved, &frames, &poses, &protocol).unwrap()
    };
    // Queries: frames 50 to 199 (150); revisit queries: the second lap (100), each with its
    // twin among q - 49 stored frames.
    let perfect = run(&|q, j| oracle(&poses, q, j));
    assert_eq!((perfect.queries, perfect.revisit_queries), (150, 100));
    assert_eq!(perfect.max_f1, 1.0);
    assert_eq!(perfect.recall_at_full_precision, 1.0);
    assert_eq!(perfect.extended_precision, 1.0);
    assert_eq!((perfect.recall_at(1), perfect.recall_at(5)), (1.0, 1.0));
    // A random candidate: E[TP] = sum over the second lap of 1 / n, n = 51 ... 150.
    let expected: f64 = (51..=150).map(|n| 1.0 / f64::from(n)).sum();
    assert!((perfect.chance.max_f1 - 2.0 * expected / 250.0).abs() < 1e-12);
    assert!((perfect.chance.recall_at_k[0] - expected / 100.0).abs() < 1e-12);
    // k draws hold the twin with chance k / n.
    let at_5: f64 = (51..=150).map(|n| 5.0 / f64::from(n)).sum::<f64>() / 100.0;
    assert!((perfect.chance.recall_at_k[4] - at_5).abs() < 1e-12);
    // A detector that prefers the frame after the twin (4 m away, a wrong detection) but
    // keeps the twin second: recall@1 0, recall@2 1, and no true top candidate.
    let off_by_one = run(&|q, j| {
        if j + 99 == q {
            1.0
        } else if j + 100 == q {
            0.9
        } else {
            0.0
        }
    });
    assert_eq!(
        (off_by_one.recall_at(1), off_by_one.recall_at(2)),
        (0.0, 1.0)
    );
    assert_eq!(
        (off_by_one.max_f1, off_by_one.extended_precision),
        (0.0, 0.0)
    );
}
