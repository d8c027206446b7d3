//! Seeded synthetic inputs for benchmarks (criterion and `cargo xtask bench`): a labelled scan
//! shaped like a suburban SemanticKITTI scan, random graphs and random model inputs.

use crate::{Label, LabelledScan, ModelInput, Node, Scan, SemanticGraph};
use rand::{Rng, SeedableRng};

/// Appends `points` with raw class `semantic` and `instance`, in reverse order.
fn add(scan: &mut LabelledScan, points: Vec<[f32; 3]>, semantic: u16, instance: u16) {
    for p in points.into_iter().rev() {
        scan.scan.xyz.push(p);
        scan.scan.remission.push(0.3);
        scan.labels.push(Label::new(semantic, instance));
    }
}

/// A scan of at least `total` points (about 6% more: the shares below add up to 1.06) with
/// the class shares of a suburban KITTI scan, deterministic in `seed`: road and sidewalk around the sensor, building walls, vegetation, terrain, fences,
/// parked cars (with instance ids), poles, trunks and signs.
///
/// ```
/// let scan = semgraph::synthetic::suburban_scan(20_000, 1);
/// assert!((20_000..21_500).contains(&scan.scan.len()));
/// assert_eq!(scan, semgraph::synthetic::suburban_scan(20_000, 1));
/// ```
pub fn suburban_scan(total: usize, seed: u64) -> LabelledScan {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut scan = LabelledScan {
        scan: Scan::default(),
        labels: Vec::new(),
        dropped_non_finite: 0,
    };
    let share = |f: f64| (total as f64 * f) as usize;
    // Ground: range density falls off like a spinning LiDAR's (uniform in range, not area).
    let ground = |rng: &mut rand_chacha::ChaCha8Rng, r_max: f32, band: (f32, f32)| {
        let r = rng.random_range(3.0..r_max);
        let a = rng.random_range(0.0..std::f32::consts::TAU);
        let (x, y) = (r * a.cos(), r * a.sin());
        [
            x,
            y.clamp(band.0, band.1),
            -1.73 + rng.random_range(-0.02..0.02),
        ]
    };
    let r = &mut rng;
    let mut points = Vec::new();
    for _ in 0..share(0.30) {
        points.push(ground(r, 50.0, (-4.0, 4.0)));
    }
    add(&mut scan, points, 40, 0);
    for side in [-1.0f32, 1.0] {
        let mut s = Vec::new();
        for _ in 0..share(0.05) {
            let p = ground(r, 40.0, (-50.0, 50.0));
            s.push([p[0], side * (4.0 + (p[1].abs() % 3.0)), p[2] + 0.1]);
        }
        add(&mut scan, s, 48, 0);
        // Building facades every 25 m, vegetation between them, terrain behind the sidewalk.
        for b in 0..4 {
            let x0 = -45.0 + 25.0 * b as f32;
            let mut w = Vec::new();
            for _ in 0..share(0.03) {
                w.push([
                    x0 + r.random_range(0.0..15.0),
                    side * 12.0,
                    r.random_range(-1.7..6.0),
                ]);
            }
            add(&mut scan, w, 50, 0);
            let mut v = Vec::new();
            let c = [x0 + 19.0, side * 10.0, 1.0];
            for _ in 0..share(0.025) {
                v.push([
                    c[0] + r.random_range(-3.0..3.0),
                    c[1] + r.random_range(-2.0..2.0),
                    c[2] + r.random_range(-1.5..2.5),
                ]);
            }
            add(&mut scan, v, 70, 0);
        }
        let mut t = Vec::new();
        for _ in 0..share(0.04) {
            t.push([
                r.random_range(-40.0..40.0),
                side * r.random_range(7.0..11.0),
                -1.6 + r.random_range(-0.05..0.05),
            ]);
        }
        add(&mut scan, t, 72, 0);
        let mut f = Vec::new();
        for _ in 0..share(0.02) {
            f.push([
                r.random_range(-30.0..30.0),
                side * 7.0,
                r.random_range(-1.6..-0.4),
            ]);
        }
        add(&mut scan, f, 51, 0);
    }
    // Parked cars with instance ids; poles, trunks and signs without.
    for k in 0..12u16 {
        let c = [
            -33.0 + 6.0 * f32::from(k),
            if k % 2 == 0 { 3.0 } else { -3.0 },
            -1.0,
        ];
        let mut car = Vec::new();
        for _ in 0..share(0.006) {
            car.push([
                c[0] + r.random_range(-2.1..2.1),
                c[1] + r.random_range(-0.9..0.9),
                c[2] + r.random_range(-0.7..0.7),
            ]);
        }
        add(&mut scan, car, 10, k + 1);
    }
    for (class, count, height) in [(80u16, 12, 6.0f32), (71, 10, 2.5), (81, 6, 0.8)] {
        for k in 0..count {
            let c = [
                -40.0 + 80.0 / count as f32 * k as f32,
                if k % 2 == 0 { 5.5 } else { -5.5 },
            ];
            let mut p = Vec::new();
            for _ in 0..share(0.001) {
                p.push([
                    c[0] + r.random_range(-0.1..0.1),
                    c[1] + r.random_range(-0.1..0.1),
                    r.random_range(-1.7..-1.7 + height),
                ]);
            }
            add(&mut scan, p, class, 0);
        }
    }
    // The rest of the budget: more road.
    let mut rest = Vec::new();
    while scan.scan.len() + rest.len() < total {
        rest.push(ground(r, 50.0, (-4.0, 4.0)));
    }
    add(&mut scan, rest, 40, 0);
    scan
}

/// `count` random graphs of `valid` nodes laid out in `node_num` columns (12 classes, boxes
/// around centroids spread over 80 m), reproducible from `seed`.
///
/// ```
/// let inputs = semgraph::synthetic::random_inputs(2, 50, 40, 7);
/// assert_eq!((inputs.len(), inputs[0].node_num, inputs[0].valid), (2, 50, 40));
/// assert_ne!(inputs[0], inputs[1]);
/// ```
pub fn random_inputs(count: usize, node_num: usize, valid: usize, seed: u64) -> Vec<ModelInput> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    (0..count)
        .map(|_| {
            let n = node_num;
            let mut input = ModelInput {
                node_num: n,
                valid,
                bbox: vec![0.0; 6 * n],
                centroid: vec![0.0; 3 * n],
                one_hot: vec![0.0; 12 * n],
                descriptor: None,
            };
            for col in 0..valid.min(n) {
                for axis in 0..3 {
                    let c: f32 = rng.random_range(-40.0..40.0);
                    let half: f32 = rng.random_range(0.2..3.0);
                    input.centroid[axis * n + col] = c;
                    input.bbox[(2 * axis) * n + col] = c - half;
                    input.bbox[(2 * axis + 1) * n + col] = c + half;
                }
                input.one_hot[rng.random_range(0..12) * n + col] = 1.0;
            }
            input
        })
        .collect()
}

/// `count` random graphs of `nodes` nodes each (12 classes, boxes around centroids spread
/// over 80 m, no edges), reproducible from `seed`.
///
/// ```
/// let graphs = semgraph::synthetic::random_graphs(2, 60, 7);
/// assert_eq!((graphs.len(), graphs[0].len()), (2, 60));
/// assert_ne!(graphs[0], graphs[1]);
/// ```
pub fn random_graphs(count: usize, nodes: usize, seed: u64) -> Vec<SemanticGraph> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    (0..count)
        .map(|_| SemanticGraph {
            nodes: (0..nodes)
                .map(|_| {
                    let c: [f32; 3] = [(); 3].map(|_| rng.random_range(-40.0..40.0));
                    let h: [f32; 3] = [(); 3].map(|_| rng.random_range(0.2..3.0));
                    Node::centred_box(rng.random_range(0..12), c, h, 100)
                })
                .collect(),
            ..Default::default()
        })
        .collect()
}

/// `count` seeded vectors of `size` values, each in [-0.5, 0.5): stand-ins for graph vectors
/// in throughput measurements.
///
/// ```
/// let v = semgraph::synthetic::random_vectors(3, 32, 1);
/// assert!(v.len() == 3 && v.iter().all(|x| x.len() == 32 && x.iter().all(|c| c.abs() <= 0.5)));
/// ```
pub fn random_vectors(count: usize, size: usize, seed: u64) -> Vec<Vec<f32>> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    (0..count)
        .map(|_| (0..size).map(|_| rng.random_range(-0.5..0.5)).collect())
        .collect()
}
