//! Evaluation pairs of the protocol: two scans are a revisit (positive) when their camera-frame
//! positions are within 3 m in the x-z plane, a non-revisit (negative) beyond 20 m; pairs in
//! between are ambiguous and left out.

use crate::io::{read_text, write_atomic};
use crate::math::Iso3;
use crate::{Error, Result};
use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Distance thresholds of the protocol.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PairThresholds {
    /// Pairs at most this far apart (metres) are revisits.
    pub positive: f64,
    /// Pairs at least this far apart are non-revisits.
    pub negative: f64,
}

impl Default for PairThresholds {
    /// 3 m and 20 m, as the paper and SG_PR.
    fn default() -> Self {
        PairThresholds {
            positive: 3.0,
            negative: 20.0,
        }
    }
}

impl PairThresholds {
    /// The label of a pair at `distance`: `Some(true)` revisit, `Some(false)` non-revisit,
    /// `None` ambiguous.
    pub fn label(&self, distance: f64) -> Option<bool> {
        if distance <= self.positive {
            Some(true)
        } else if distance >= self.negative {
            Some(false)
        } else {
            None
        }
    }
}

/// The protocol distance between two camera-frame poses: `hypot(x_i - x_j, z_i - z_j)`.
pub fn protocol_distance(a: &Iso3, b: &Iso3) -> f64 {
    let (p, q) = (a.translation.vector, b.translation.vector);
    (p.x - q.x).hypot(p.z - q.z)
}

/// One labelled pair of frames.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LabelledPair {
    /// First frame.
    pub i: usize,
    /// Second frame.
    pub j: usize,
    /// Whether the pair is a revisit.
    pub positive: bool,
    /// Protocol distance in metres.
    pub distance: f64,
}

/// Labelled pairs with the counts of what was kept and left out.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PairSet {
    /// The labelled pairs.
    pub pairs: Vec<LabelledPair>,
    /// Pairs left out because they fell between the thresholds.
    pub ambiguous: usize,
}

/// Counts of a pair set, written next to a pair list.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PairCounts {
    /// Revisit pairs.
    pub positives: usize,
    /// Non-revisit pairs.
    pub negatives: usize,
    /// Ambiguous pairs left out.
    pub ambiguous: usize,
    /// The thresholds used.
    pub thresholds: PairThresholds,
    /// The seed of a generated list, if generated.
    pub seed: Option<u64>,
}

impl PairSet {
    /// Number of revisit pairs.
    pub fn positives(&self) -> usize {
        self.pairs.iter().filter(|p| p.positive).count()
    }

    /// Number of non-revisit pairs.
    pub fn negatives(&self) -> usize {
        self.pairs.len() - self.positives()
    }

    /// The counts of this set.
    pub fn counts(&self, thresholds: PairThresholds, seed: Option<u64>) -> PairCounts {
        PairCounts {
            positives: self.positives(),
            negatives: self.negatives(),
            ambiguous: self.ambiguous,
            thresholds,
            seed,
        }
    }
}

/// Parses a pair list: one `i j` frame pair a line; further columns (the label and the
/// distance of a list written by `xtask pairs`) must be numbers, and are not read.
///
/// # Errors
/// [`Error::Parse`] naming the file and line when a line does not start with two frame
/// numbers, or a further column is not a number (`2 3 x`).
pub fn pair_list_from_str(path: &Path, text: &str) -> Result<Vec<(usize, usize)>> {
    let mut pairs = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let mut fields = line.split_whitespace();
        let mut frame = || fields.next().and_then(|f| f.parse::<usize>().ok());
        let (Some(i), Some(j)) = (frame(), frame()) else {
            return Err(Error::parse(
                path,
                n + 1,
                format!("expected two frame numbers, found `{line}`"),
            ));
        };
        if let Some(extra) = fields.find(|f| !f.parse::<f64>().is_ok_and(f64::is_finite)) {
            return Err(Error::parse(
                path,
                n + 1,
                format!("`{extra}` after the frame pair is not a number"),
            ));
        }
        pairs.push((i, j));
    }
    Ok(pairs)
}

/// Reads a pair list such as `../shared/kitti/pair_lists/NN.txt`.
///
/// # Errors
/// [`Error::Io`] or [`Error::Parse`], naming the file.
pub fn read_pair_list(path: &Path) -> Result<Vec<(usize, usize)>> {
    pair_list_from_str(path, &read_text(path)?)
}

/// Labels frame pairs by their protocol distance under camera-frame `poses`; `source` names
/// the pair list in errors.
///
/// # Errors
/// [`Error::Invalid`] when a pair names a frame without a pose.
pub fn label_pairs(
    source: &str,
    pairs: &[(usize, usize)],
    poses: &[Iso3],
    thresholds: PairThresholds,
) -> Result<PairSet> {
    let mut set = PairSet::default();
    for &(i, j) in pairs {
        let (Some(a), Some(b)) = (poses.get(i), poses.get(j)) else {
            return Err(Error::invalid(
                source,
                format!("pair ({i}, {j}) outside {} poses", poses.len()),
            ));
        };
        let distance = protocol_distance(a, b);
        match thresholds.label(distance) {
            Some(positive) => set.pairs.push(LabelledPair {
                i,
                j,
                positive,
                distance,
            }),
            None => set.ambiguous += 1,
        }
    }
    Ok(set)
}

/// How to generate a pair list for a sequence.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairGeneration {
    /// Distance thresholds.
    pub thresholds: PairThresholds,
    /// Negatives drawn per positive (at most every distant pair there is; zero, negative
    /// or NaN: none).
    pub negatives_per_positive: f64,
    /// Seed of the random draw.
    pub seed: u64,
    /// Revisits of frames closer than this in the sequence are left out (0: none, as SG_PR's
    /// lists, which include each frame paired with itself; a gap keeps only true revisits).
    /// Non-revisits are drawn at any gap.
    pub min_frame_gap: usize,
}

impl PairGeneration {
    /// The protocol of SSC (Li et al., IROS 2021; `lilin-hitcrt/SSC`, `script/gen_pairs.py`):
    /// revisits within 3 m and more than 50 frames apart, non-revisits beyond 20 m at any
    /// gap, drawn to 100 times the revisits with `seed`.
    ///
    /// ```
    /// let ssc = semgraph::pairs::PairGeneration::ssc(7);
    /// assert_eq!((ssc.min_frame_gap, ssc.negatives_per_positive, ssc.seed), (51, 100.0, 7));
    /// ```
    pub fn ssc(seed: u64) -> PairGeneration {
        PairGeneration {
            thresholds: PairThresholds::default(),
            negatives_per_positive: 100.0,
            seed,
            min_frame_gap: 51,
        }
    }
}

impl PairGeneration {
    /// True revisits as SSC's protocol takes them (more than 50 frames apart, within 3 m)
    /// and as many non-revisits beyond 20 m, drawn with `seed`: training pairs for loops a
    /// SLAM system needs.
    pub fn revisits(seed: u64) -> PairGeneration {
        PairGeneration {
            negatives_per_positive: 1.0,
            ..PairGeneration::ssc(seed)
        }
    }
}

impl Default for PairGeneration {
    fn default() -> Self {
        PairGeneration {
            thresholds: PairThresholds::default(),
            negatives_per_positive: 1.0,
            seed: 0,
            min_frame_gap: 0,
        }
    }
}

/// Generates a labelled pair list the way SG_PR's published lists are made: every revisit
/// pair `i <= j` at least `min_frame_gap` frames apart (the same frame included when the gap
/// is 0), then non-revisit pairs `i < j` drawn at random (with the seed, without repeats)
/// until `negatives_per_positive` times as many; random draws that fall in the ambiguous
/// band are skipped and counted.
pub fn generate_pairs(poses: &[Iso3], config: &PairGeneration) -> PairSet {
    let frames: Vec<usize> = (0..poses.len()).collect();
    generate_over(poses, &frames, config)
}

/// Generates pairs as [`generate_pairs`] over the frames `frames` of a sequence only (e.g.
/// the scans of a strided simulation); pairs and `min_frame_gap` are in frame numbers.
/// `source` names the poses in errors.
///
/// # Errors
/// [`Error::Invalid`] when a frame has no pose.
pub fn generate_frame_pairs(
    source: &str,
    poses: &[Iso3],
    frames: &[usize],
    config: &PairGeneration,
) -> Result<PairSet> {
    let mut frames = frames.to_vec();
    frames.sort_unstable();
    frames.dedup();
    if let Some(&last) = frames.last().filter(|&&f| f >= poses.len()) {
        return Err(Error::invalid(
            source,
            format!("frame {last} has no pose ({} poses)", poses.len()),
        ));
    }
    Ok(generate_over(poses, &frames, config))
}

/// [`generate_pairs`] over ascending, distinct `frames`, each with a pose.
fn generate_over(poses: &[Iso3], frames: &[usize], config: &PairGeneration) -> PairSet {
    let t = config.thresholds;
    let mut set = PairSet::default();
    let n = frames.len();
    let gap = config.min_frame_gap;
    let pair = |i: usize, j: usize| {
        (
            frames[i],
            frames[j],
            protocol_distance(&poses[frames[i]], &poses[frames[j]]),
        )
    };
    for a in 0..frames.len() {
        for b in a..frames.len() {
            let (i, j, distance) = pair(a, b);
            if j - i >= gap && distance <= t.positive {
                set.pairs.push(LabelledPair {
                    i,
                    j,
                    positive: true,
                    distance,
                });
            }
        }
    }
    // `as` saturates: NaN and negative ratios ask for none; no more than there are pairs.
    let wanted = ((set.pairs.len() as f64 * config.negatives_per_positive).round() as usize)
        .min(n.saturating_mul(n.saturating_sub(1)) / 2);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(config.seed);
    let mut seen = std::collections::HashSet::new();
    // Give up after many fruitless draws (a sequence that has few distant pairs).
    let mut budget = wanted.saturating_mul(50).saturating_add(1000);
    while n > 1 && set.negatives() < wanted && budget > 0 {
        budget -= 1;
        let (a, b) = (rng.random_range(0..n), rng.random_range(0..n));
        let (i, j, distance) = pair(a.min(b), a.max(b));
        if i == j || !seen.insert((i, j)) {
            continue;
        }
        match t.label(distance) {
            Some(false) => set.pairs.push(LabelledPair {
                i,
                j,
                positive: false,
                distance,
            }),
            Some(true) => {} // already listed
            None => set.ambiguous += 1,
        }
    }
    set
}

/// The labelled pairs of a sequence and their counts: the published `list` labelled by
/// `poses`, or, without a list, pairs generated over `frames` (those with a scan) as
/// `generation` says; `generated` names the generated set in errors.
///
/// # Errors
/// A missing or malformed list, a listed frame without a pose, no frame to pair.
pub fn sequence_pairs(
    list: Option<&Path>,
    poses: &[Iso3],
    frames: &[usize],
    generation: &PairGeneration,
    generated: &str,
) -> Result<(PairSet, PairCounts)> {
    let thresholds = generation.thresholds;
    let (set, seed) = match list {
        Some(list) => {
            let source = list.display().to_string();
            let listed = read_pair_list(list)?;
            (label_pairs(&source, &listed, poses, thresholds)?, None)
        }
        None => (
            generate_frame_pairs(generated, poses, frames, generation)?,
            Some(generation.seed),
        ),
    };
    let counts = set.counts(thresholds, seed);
    Ok((set, counts))
}

/// Writes labelled pairs as text (`i j label distance` a line, label 1 for a revisit) and
/// their counts as JSON beside it (`FILE.counts.json`), both atomically.
///
/// # Errors
/// [`Error::Io`] naming the file, [`Error::Json`] naming the counts file when the counts do
/// not serialise.
pub fn write_labelled_pairs(path: &Path, set: &PairSet, counts: &PairCounts) -> Result<()> {
    let mut text = String::from("# i j label(1 = revisit) distance_m\n");
    for p in &set.pairs {
        text.push_str(&format!(
            "{} {} {} {:.3}\n",
            p.i,
            p.j,
            u8::from(p.positive),
            p.distance
        ));
    }
    // The counts first: a list that exists has its counts beside it, even after a kill.
    let mut counts_path = path.as_os_str().to_os_string();
    counts_path.push(".counts.json");
    let counts_path = Path::new(&counts_path);
    let json = serde_json::to_string_pretty(counts).map_err(|e| Error::json(counts_path, e))?;
    write_atomic(counts_path, json.as_bytes())?;
    write_atomic(path, text.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line_poses(n: usize, step: f64) -> Vec<Iso3> {
        (0..n)
            .map(|k| Iso3::translation(k as f64 * step, 100.0, 0.0))
            .collect()
    }

    #[test]
    fn trailing_columns_must_be_numbers() {
        let path = Path::new("list.txt");
        let pairs = pair_list_from_str(path, "0 1\n2 3 1 2.5\n# note\n").unwrap();
        assert_eq!(pairs, vec![(0, 1), (2, 3)]);
        let err = pair_list_from_str(path, "0 1\n2 3 x\n")
            .unwrap_err()
            .to_string();
        assert!(
            err.starts_with("list.txt:2:") && err.contains("`x`"),
            "{err}"
        );
        assert!(pair_list_from_str(path, "2 3 NaN\n").is_err());
    }

    #[test]
    fn distance_uses_x_and_z_only() {
        let a = Iso3::translation(0.0, 0.0, 0.0);
        let b = Iso3::translation(3.0, 50.0, 4.0);
        assert_eq!(protocol_distance(&a, &b), 5.0);
    }

    #[test]
    fn labels_follow_the_thresholds() {
        let poses = line_poses(30, 1.0);
        let set = label_pairs(
            "list",
            &[(0, 3), (0, 4), (0, 19), (0, 20), (5, 5)],
            &poses,
            PairThresholds::default(),
        )
        .unwrap();
        let labels: Vec<(usize, bool)> = set.pairs.iter().map(|p| (p.j, p.positive)).collect();
        assert_eq!(labels, vec![(3, true), (20, false), (5, true)]);
        assert_eq!(set.ambiguous, 2);
        assert!(label_pairs("list", &[(0, 99)], &poses, PairThresholds::default()).is_err());
    }

    #[test]
    fn an_extreme_negative_ratio_draws_every_distant_pair_or_none() {
        let poses = line_poses(30, 1.0);
        let ratio = |negatives_per_positive| {
            generate_pairs(
                &poses,
                &PairGeneration {
                    negatives_per_positive,
                    ..Default::default()
                },
            )
            .negatives()
        };
        // Pairs at least 20 m apart: 10 + 9 + ... + 1.
        assert_eq!(ratio(1e300), 55);
        assert_eq!(ratio(f64::INFINITY), 55);
        assert_eq!(ratio(f64::NAN), 0);
        assert_eq!(ratio(-2.0), 0);
    }

    #[test]
    fn generation_is_seeded_and_never_ambiguous() {
        let poses = line_poses(200, 0.5);
        let config = PairGeneration {
            seed: 4,
            ..Default::default()
        };
        let a = generate_pairs(&poses, &config);
        assert_eq!(a, generate_pairs(&poses, &config));
        assert_ne!(
            a,
            generate_pairs(&poses, &PairGeneration { seed: 5, ..config })
        );
        assert_eq!(a.negatives(), a.positives());
        let t = PairThresholds::default();
        assert!(
            a.pairs
                .iter()
                .all(|p| t.label(p.distance) == Some(p.positive))
        );
        // All revisits with i <= j: frames within 3 m = 6 steps of 0.5 m.
        let expected: usize = (0..200).map(|i: usize| (200 - i).min(7)).sum();
        assert_eq!(a.positives(), expected);
        // A frame gap of 3 keeps only the revisits 3 to 6 frames apart.
        let gapped = generate_pairs(
            &poses,
            &PairGeneration {
                min_frame_gap: 3,
                ..config
            },
        );
        assert!(gapped.pairs.iter().all(|p| !p.positive || p.j - p.i >= 3));
        assert_eq!(
            gapped.positives(),
            (0..200)
                .map(|i: usize| (200 - i).saturating_sub(3).min(4))
                .sum::<usize>()
        );
    }

    #[test]
    fn generation_over_some_frames_pairs_frame_numbers() {
        // Every 2nd frame of a line with 0.5 m steps: frames 1 m apart.
        let poses = line_poses(60, 0.5);
        let frames: Vec<usize> = (0..60).step_by(2).collect();
        let config = PairGeneration {
            min_frame_gap: 4,
            ..Default::default()
        };
        let set = generate_frame_pairs("poses", &poses, &frames, &config).unwrap();
        assert!(
            set.pairs
                .iter()
                .all(|p| p.i % 2 == 0 && p.j % 2 == 0 && p.j - p.i >= 4)
        );
        // Revisits within 3 m = 6 frames, at least 4 frames apart: j - i in {4, 6}.
        let expected: usize = frames
            .iter()
            .map(|&i| [4, 6].iter().filter(|&&d| i + d < 60).count())
            .sum();
        assert_eq!(set.positives(), expected);
        assert_eq!(set.negatives(), expected);
        assert!(generate_frame_pairs("poses", &poses, &[3, 60], &config).is_err());
    }

    /// A drive around a square block of 40 m sides, 1 m a frame, twice: every place is
    /// revisited 160 frames later.
    fn square_loop() -> Vec<Iso3> {
        (0..320)
            .map(|k| {
                let s = (k % 160) as f64;
                let (x, z) = match (s / 40.0) as usize {
                    0 => (s, 0.0),
                    1 => (40.0, s - 40.0),
                    2 => (120.0 - s, 40.0),
                    _ => (0.0, 160.0 - s),
                };
                Iso3::translation(x, 0.0, z)
            })
            .collect()
    }

    #[test]
    fn the_ssc_protocol_keeps_revisits_over_50_frames_and_near_non_revisits() {
        let poses = square_loop();
        // 10 non-revisits a revisit here: the 320 frames hold fewer distant pairs than 100.
        let config = PairGeneration {
            negatives_per_positive: 10.0,
            ..PairGeneration::ssc(3)
        };
        let set = generate_pairs(&poses, &config);
        let brute_force = (0..320)
            .flat_map(|i| (i + 51..320).map(move |j| (i, j)))
            .filter(|&(i, j)| protocol_distance(&poses[i], &poses[j]) <= 3.0)
            .count();
        assert!(brute_force > 1000, "{brute_force}");
        assert_eq!(set.positives(), brute_force);
        assert!(set.pairs.iter().all(|p| !p.positive || p.j - p.i > 50));
        assert_eq!(set.negatives(), 10 * brute_force);
        // Non-revisits are drawn at any gap: some are under 50 frames apart (20 m along
        // the block is 20 frames).
        assert!(set.pairs.iter().any(|p| !p.positive && p.j - p.i < 50));
        assert!(set.pairs.iter().all(|p| p.positive || p.distance >= 20.0));
        assert_eq!(set, generate_pairs(&poses, &config));
    }

    #[test]
    fn malformed_list_names_line() {
        let err = pair_list_from_str(Path::new("01.txt"), "1 2\n3 x\n").unwrap_err();
        assert!(err.to_string().starts_with("01.txt:2:"), "{err}");
    }
}
