//! `cargo xtask evaluate` as a user runs it: Scan Context, ISC, Semantic Scan Context and a
//! network record on a small constructed sequence (a street of poles seen from eight
//! places), on a pair list and as a retrieval run, and the bad inputs that must fail with
//! the file named and nothing written.

use crate::common::brute_force_max_f1;
use burn::prelude::Backend;
use semeval::{Evaluation, read_scores};
use semgat::{CpuBackend, ModelConfig, checkpoint};
use semgraph::calib::write_calib;
use semgraph::dataset::SequenceDir;
use semgraph::labels::write_labels;
use semgraph::math::Iso3;
use semgraph::poses::write_poses;
use semgraph::{Label, Scan};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Where the sensor is at each frame (camera-frame x, metres along the street). Frames 0-2
/// are within 1 m of each other, 3-5 and 7 far away, 6 at 10 m (ambiguous against 0-2).
const PLACES: [f64; 8] = [0.0, 0.5, 1.0, 40.0, 60.0, 80.0, 10.0, 120.0];

/// The scanned frames: every place but the last has a scan.
const SCANNED: usize = 7;

/// The pair list: 4 revisits (two self pairs), 4 non-revisits, 1 ambiguous.
const PAIRS: &str = "# i j\n0 0\n0 1\n1 1\n0 2\n0 4\n1 5\n2 5\n0 3\n0 6\n";

/// A deterministic pseudo-random number in [0, 1) for `k` (splitmix64).
fn unit(k: u64) -> f64 {
    let mut z = k.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    (z ^ (z >> 31)) as f64 / 2f64.powi(64)
}

/// The street: 150 poles of random heights at random places beside a 300 m road, and a
/// parked car every 20 m: `(x, y), height, raw class, instance`.
fn street() -> Vec<([f64; 2], f64, u16, u16)> {
    let mut things = Vec::new();
    for k in 0..150u64 {
        let side = if unit(3 * k) < 0.5 { -1.0 } else { 1.0 };
        let place = [
            -100.0 + 300.0 * unit(3 * k + 1),
            side * (5.0 + 10.0 * unit(3 * k + 2)),
        ];
        things.push((place, 1.5 + 10.0 * unit(1000 + k), 80, 0));
    }
    for k in 0..12u16 {
        things.push(([-50.0 + 20.0 * f64::from(k), 3.0], 1.5, 10, k + 1));
    }
    things
}

/// Writes the constructed sequence `00` (scans of the street from each place, labels,
/// camera poses along x, identity calibration).
fn write_street(root: &Path) -> SequenceDir {
    let seq = SequenceDir::new(root, "00");
    let things = street();
    for (frame, &at) in PLACES.iter().enumerate().take(SCANNED) {
        let mut xyz = Vec::new();
        let mut labels = Vec::new();
        for &([x, y], height, class, instance) in &things {
            for k in 0..30 {
                let z = -1.73 + height * f64::from(k) / 29.0;
                let dx = 0.2 * f64::from(k % 3);
                xyz.push([(x + dx - at) as f32, y as f32, z as f32]);
                labels.push(Label::new(class, instance));
            }
        }
        Scan {
            remission: (0..xyz.len()).map(|k| (k % 10) as f32 / 10.0).collect(),
            xyz,
        }
        .write(&seq.velodyne(frame))
        .unwrap();
        write_labels(&seq.labels(frame), &labels).unwrap();
    }
    let poses: Vec<Iso3> = PLACES
        .iter()
        .map(|&x| Iso3::translation(x, 0.0, 0.0))
        .collect();
    write_poses(&seq.poses(), &poses).unwrap();
    write_calib(&seq.calib(), &Iso3::identity()).unwrap();
    seq
}

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(args)
        .output()
        .expect("run xtask")
}

fn ok(args: &[&str]) -> String {
    let out = run(args);
    assert!(
        out.status.success(),
        "xtask {args:?} failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// Runs `args`, expects failure and returns stderr.
fn fails(args: &[&str]) -> String {
    let out = run(args);
    assert!(!out.status.success(), "xtask {args:?} succeeded");
    String::from_utf8(out.stderr).unwrap()
}

fn s(path: &Path) -> &str {
    path.to_str().expect("temp paths are UTF-8")
}

/// A temporary folder with the street, its pair list and room for outputs.
struct Fixture {
    dir: tempfile::TempDir,
}

impl Fixture {
    fn new() -> Fixture {
        let dir = tempfile::tempdir().unwrap();
        write_street(&dir.path().join("data"));
        std::fs::write(dir.path().join("pairs.txt"), PAIRS).unwrap();
        Fixture { dir }
    }

    fn path(&self, name: &str) -> PathBuf {
        self.dir.path().join(name)
    }

    /// `evaluate --method M --dataset data --sequence 00 --pairs P --out O`.
    fn descriptor(&self, method: &str, pairs: &Path, out: &Path) -> Vec<String> {
        let data = self.path("data");
        [
            "evaluate",
            "--method",
            method,
            "--dataset",
            s(&data),
            "--sequence",
            "00",
            "--pairs",
            s(pairs),
            "--out",
            s(out),
        ]
        .map(String::from)
        .to_vec()
    }

    /// `evaluate --graphs G --pairs pairs.txt --checkpoint C --out O`.
    fn network(&self, graphs: &Path, checkpoint: &Path, out: &Path) -> Vec<String> {
        let pairs = self.path("pairs.txt");
        [
            "evaluate",
            "--graphs",
            s(graphs),
            "--pairs",
            s(&pairs),
            "--checkpoint",
            s(checkpoint),
            "--out",
            s(out),
        ]
        .map(String::from)
        .to_vec()
    }

    /// Builds the graphs with `xtask graphs`; returns the sequence's graph folder.
    fn graphs(&self) -> PathBuf {
        let (data, graphs) = (self.path("data"), self.path("graphs"));
        ok(&[
            "graphs",
            "--dataset",
            s(&data),
            "--sequence",
            "00",
            "--out",
            s(&graphs),
        ]);
        graphs.join("00")
    }
}

fn refs(args: &[String]) -> Vec<&str> {
    args.iter().map(String::as_str).collect()
}

fn metrics(out: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap()
}

#[test]
fn scan_context_isc_and_ssc_score_the_listed_pairs() {
    let f = Fixture::new();
    for method in ["sc", "isc", "ssc"] {
        let out = f.path(method);
        let stdout = ok(&refs(&f.descriptor(method, &f.path("pairs.txt"), &out)));
        assert!(
            stdout.contains("4 revisits, 4 non-revisits (1 ambiguous left out)"),
            "{stdout}"
        );
        let scored = read_scores(&out.join("scores.csv")).unwrap();
        let listed: Vec<(usize, usize, bool)> =
            scored.iter().map(|p| (p.i, p.j, p.positive)).collect();
        assert_eq!(
            listed,
            [
                (0, 0, true),
                (0, 1, true),
                (1, 1, true),
                (0, 2, true),
                (0, 4, false),
                (1, 5, false),
                (2, 5, false),
                (0, 3, false)
            ]
        );
        // A scan against itself is at distance 0: similarity exactly 1.
        assert_eq!((scored[0].score, scored[2].score), (1.0, 1.0));
        // Places a metre apart look alike; places 40 m and more apart do not.
        let m = metrics(&out);
        assert_eq!(m["method"], method);
        assert_eq!(m["ambiguous"], 1);
        assert_eq!(m["max_f1"], 1.0, "{m}");
        assert_eq!(m["roc_auc"], 1.0, "{m}");
        // A perfect ranking: precision 1 at the first threshold, recall 1 at precision 1.
        assert_eq!(m["ep"], 1.0, "{m}");
        // Chance of 4 revisits in 8 pairs: max F1 2p/(1+p) = 2/3, AP p = 1/2.
        let chance = m["chance"]["max_f1"].as_f64().unwrap();
        assert!((chance - 2.0 / 3.0).abs() < 1e-12);
        assert_eq!(m["chance"]["average_precision"], 0.5);
        // metrics.json holds the metrics of the scores in scores.csv.
        let again = Evaluation::new("scores.csv", &scored).unwrap();
        assert_eq!(m["threshold"], again.threshold);
    }
}

#[test]
fn a_retrieval_run_scores_each_query_against_the_frames_before_it() {
    let f = Fixture::new();
    let data = f.path("data");
    for method in ["sc", "ssc"] {
        let out = f.path(&format!("retrieval-{method}"));
        let stdout = ok(&[
            "evaluate",
            "--method",
            method,
            "--protocol",
            "retrieval",
            "--min-frame-gap",
            "2",
            "--dataset",
            s(&data),
            "--sequence",
            "00",
            "--out",
            s(&out),
        ]);
        // Frames 2 to 6 query (each searches the frames at least 2 back); only frame 2 has
        // a stored frame within 3 m (frame 0, 1 m back), and finds it.
        assert!(stdout.contains("5 queries, 1 revisit queries"), "{stdout}");
        let m = metrics(&out);
        assert_eq!(m["evaluation"]["recall_at_k"][0], 1.0, "{m}");
        assert_eq!(m["loose"]["protocol"]["radius"], 5.0, "{m}");
        let retrieved = semeval::retrieval::read_retrieved(&out.join("retrieval.csv")).unwrap();
        let queries: Vec<usize> = retrieved.iter().map(|r| r.query).collect();
        assert_eq!(queries, [2, 3, 4, 5, 6]);
        assert_eq!(retrieved[0].candidates[0].frame, 0);
    }
    // A retrieval run without a revisit query has no recall to measure.
    let err = fails(&[
        "evaluate",
        "--method",
        "sc",
        "--protocol",
        "retrieval",
        "--min-frame-gap",
        "3",
        "--dataset",
        s(&data),
        "--sequence",
        "00",
        "--out",
        s(&f.path("none")),
    ]);
    assert!(err.contains("0 revisits"), "{err}");
    assert!(!f.path("none").exists());
}

/// Saves an untrained model of `config` as the record `DIR/NAME.{mpk,json}`.
fn save_record(config: &ModelConfig, stem: &Path) -> PathBuf {
    let device = Default::default();
    CpuBackend::seed(&device, 1);
    let model = config.init::<CpuBackend>(&device);
    checkpoint::save(&model, config, stem).unwrap()
}

#[test]
fn a_network_record_scores_the_graphs_and_must_hold_the_model_named() {
    let f = Fixture::new();
    let graphs = f.graphs();
    let record = save_record(&ModelConfig::paper(), &f.path("model/paper"));
    let out = f.path("out");
    let stdout = ok(&refs(&f.network(&graphs, &record, &out)));
    assert!(
        stdout.starts_with("paper: 4 revisits, 4 non-revisits"),
        "{stdout}"
    );
    let scored = read_scores(&out.join("scores.csv")).unwrap();
    assert_eq!(scored.len(), 8);
    let m = metrics(&out);
    let max_f1 = m["max_f1"].as_f64().unwrap();
    assert!((max_f1 - brute_force_max_f1(&scored)).abs() < 1e-12, "{m}");
    assert_eq!(m["positives"], 4);
    assert_eq!(m["negatives"], 4);

    // The same record asked to be SGPR: refused, nothing written.
    let refused = f.path("refused");
    let mut wrong = f.network(&graphs, &record, &refused);
    wrong.extend(["--model".into(), "sgpr".into()]);
    let err = fails(&refs(&wrong));
    assert!(
        err.contains("holds another model than the published Sgpr"),
        "{err}"
    );
    assert!(!refused.exists());

    // An SGPR record is read with its own configuration.
    let sgpr = save_record(&ModelConfig::sgpr(), &f.path("model/sgpr"));
    let sgpr_out = f.path("sgpr");
    let mut sgpr_args = f.network(&graphs, &sgpr, &sgpr_out);
    sgpr_args.extend(["--model".into(), "sgpr".into()]);
    assert!(ok(&refs(&sgpr_args)).starts_with("sgpr: 4 revisits"));

    // The same record as a retrieval run over every graph, the graphs' poses labelling it.
    let retrieval = f.path("retrieval");
    ok(&[
        "evaluate",
        "--protocol",
        "retrieval",
        "--min-frame-gap",
        "2",
        "--graphs",
        s(&graphs),
        "--checkpoint",
        s(&record),
        "--out",
        s(&retrieval),
    ]);
    let m = metrics(&retrieval);
    assert_eq!(
        (
            m["evaluation"]["queries"].as_u64(),
            m["evaluation"]["revisit_queries"].as_u64()
        ),
        (Some(5), Some(1))
    );
    let retrieved = semeval::retrieval::read_retrieved(&retrieval.join("retrieval.csv")).unwrap();
    assert_eq!(
        (retrieved[0].query, retrieved[0].candidates[0].frame),
        (2, 0)
    );
}

#[test]
fn a_released_checkpoint_of_another_model_is_refused() {
    let Some(slc) =
        semgraph::shared::shared_path_for_test("reference/checkpoints/slc_fusion_best.pth")
    else {
        return;
    };
    let f = Fixture::new();
    let graphs = f.graphs();
    let out = f.path("out");
    let args = f.network(&graphs, &slc, &out);
    let mut as_sgpr = args.clone();
    as_sgpr.extend(["--model".into(), "sgpr".into()]);
    let err = fails(&refs(&as_sgpr));
    assert!(
        err.contains("slc_fusion_best.pth") && err.contains("key"),
        "{err}"
    );
    assert!(!out.exists());
    // Without --model the file is recognised as the paper's model.
    assert!(ok(&refs(&args)).starts_with("slc_fusion_best: 4 revisits"));
}

#[test]
fn bad_input_fails_with_the_file_named_and_nothing_written() {
    let f = Fixture::new();
    let out = f.path("out");

    // A pair naming a frame that has a pose but no scan.
    let missing = f.path("missing.txt");
    std::fs::write(&missing, "0 1\n0 7\n").unwrap();
    let err = fails(&refs(&f.descriptor("sc", &missing, &out)));
    assert!(
        err.contains("missing.txt: pair (0, 7) names frame 7")
            && err.contains("000007.bin does not exist"),
        "{err}"
    );
    // A frame beyond the poses.
    std::fs::write(&missing, "0 1\n2 30\n").unwrap();
    let err = fails(&refs(&f.descriptor("isc", &missing, &out)));
    assert!(
        err.contains("missing.txt: pair (2, 30) outside 8 poses"),
        "{err}"
    );

    // A list whose only pair is ambiguous, and one with none at all.
    let empty = f.path("empty.txt");
    for text in ["0 6\n", "# nothing\n"] {
        std::fs::write(&empty, text).unwrap();
        let err = fails(&refs(&f.descriptor("sc", &empty, &out)));
        assert!(err.contains("empty.txt: no pairs to evaluate"), "{err}");
    }
    // Only revisits.
    std::fs::write(&empty, "0 1\n").unwrap();
    let err = fails(&refs(&f.descriptor("sc", &empty, &out)));
    assert!(err.contains("1 revisits and 0 non-revisits"), "{err}");

    // A missing graph, and a checkpoint that is not one.
    let graphs = f.graphs();
    std::fs::remove_file(graphs.join("000005.json")).unwrap();
    let record = save_record(&ModelConfig::paper(), &f.path("paper"));
    let network = |checkpoint: &Path| fails(&refs(&f.network(&graphs, checkpoint, &out)));
    let err = network(&record);
    assert!(
        err.contains("pairs.txt: pair (1, 5) names frame 5") && err.contains("000005.json"),
        "{err}"
    );
    let garbage = f.path("garbage.pth");
    std::fs::write(&garbage, b"not a zip").unwrap();
    let err = network(&garbage);
    assert!(
        err.contains("garbage.pth") && err.contains("not a readable checkpoint"),
        "{err}"
    );
    assert!(!out.exists(), "a failed run left {}", out.display());
}
