//! What a labelled scan is made of ([`ScanStats`]), to compare simulated scans with real
//! ones (`cargo xtask scan-stats`, `scripts/real_vs_simulated.py`): points, each learning
//! class's share of them and mean remission, ranges, semantic-graph nodes per class, Scan
//! Context bin occupancy and mean bin height, and the ground's roughness.

use anyhow::Context;
use semeval::{ScanContext, ScanContextConfig};
use semgraph::{ClassMap, GraphConfig, LabelledScan, build_graph};
use serde::Serialize;
use std::collections::{BTreeMap, HashMap};

/// Upper edges of the range bins (metres, 3-D); a last bin holds what is beyond.
const RANGE_EDGES: [f32; 4] = [10.0, 20.0, 40.0, 80.0];

/// Learning classes whose points are the ground.
const GROUND: [&str; 5] = ["road", "parking", "sidewalk", "other-ground", "terrain"];

/// Side of the ground cells (metres).
const GROUND_CELL: f32 = 1.0;

/// Ground cells are taken this far out (metres, x-y).
const GROUND_RANGE: f32 = 30.0;

/// A ground cell counts with at least this many points.
const GROUND_CELL_POINTS: usize = 5;

/// What one labelled scan is made of.
#[derive(Debug, Serialize)]
pub struct ScanStats {
    /// Frame number.
    pub frame: usize,
    /// Points of the scan.
    pub points: usize,
    /// Points per learning class (classes with none left out).
    pub class_points: BTreeMap<String, usize>,
    /// Mean remission per learning class (classes with no point left out).
    pub class_remission: BTreeMap<String, f64>,
    /// Points per range bin: below 10, 20, 40 and 80 m, then beyond.
    pub range_points: Vec<usize>,
    /// Semantic-graph nodes per node class (the default graph settings).
    pub nodes: BTreeMap<String, usize>,
    /// Share of Scan Context's 20 x 60 bins that hold a point.
    pub sc_occupancy: f64,
    /// Mean of the occupied bins' maximum height (metres above a 2 m sensor height).
    pub sc_mean_height: f64,
    /// Mean over 1 m ground cells within 30 m (5 points or more) of the standard deviation
    /// of their points' heights (metres); 0 without such a cell.
    pub ground_roughness: f64,
}

impl ScanStats {
    /// The statistics of `scan` (frame `frame`) under `map`'s classes.
    ///
    /// # Errors
    /// Scan Context's settings (never, for its published ones).
    pub fn of(frame: usize, scan: &LabelledScan, map: &ClassMap) -> anyhow::Result<ScanStats> {
        let names = map.learning_classes();
        let (xyz, remission) = (&scan.scan.xyz, &scan.scan.remission);
        let mut counts = vec![0usize; names.len()];
        let mut sums = vec![0.0f64; names.len()];
        let mut range_points = vec![0usize; RANGE_EDGES.len() + 1];
        let mut cells: HashMap<(i32, i32), Vec<f32>> = HashMap::new();
        for (k, (p, label)) in xyz.iter().zip(&scan.labels).enumerate() {
            let class = usize::from(map.learning_class(label.semantic()));
            counts[class] += 1;
            sums[class] += f64::from(remission.get(k).copied().unwrap_or(0.0));
            let range = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
            range_points[RANGE_EDGES.iter().take_while(|&&e| range >= e).count()] += 1;
            if GROUND.contains(&names[class].as_str()) && p[0].hypot(p[1]) < GROUND_RANGE {
                #[allow(clippy::cast_possible_truncation)] // cells within 30 m
                let cell = (
                    (p[0] / GROUND_CELL).floor() as i32,
                    (p[1] / GROUND_CELL).floor() as i32,
                );
                cells.entry(cell).or_default().push(p[2]);
            }
        }
        let present = |c: &usize| counts[*c] > 0;
        let class_points = (0..names.len())
            .filter(present)
            .map(|c| (names[c].clone(), counts[c]))
            .collect();
        let class_remission = (0..names.len())
            .filter(present)
            .map(|c| (names[c].clone(), sums[c] / counts[c] as f64))
            .collect();
        let graph = build_graph(scan, &GraphConfig::default(), None);
        let mut nodes: BTreeMap<String, usize> = map
            .node_classes()
            .iter()
            .map(|c| (c.name.clone(), 0))
            .collect();
        for node in &graph.nodes {
            if let Some(spec) = map.node_classes().get(usize::from(node.class)) {
                *nodes.entry(spec.name.clone()).or_default() += 1;
            }
        }
        let sc = ScanContext::new(xyz, remission, &ScanContextConfig::scan_context())
            .context("Scan Context")?;
        let (rings, sectors) = (sc.rings(), sc.sectors());
        let occupied: Vec<f64> = (0..rings)
            .flat_map(|r| (0..sectors).map(move |s| (r, s)))
            .map(|(r, s)| sc.bin(r, s))
            .filter(|&h| h != 0.0)
            .collect();
        let spreads: Vec<f64> = cells
            .values()
            .filter(|z| z.len() >= GROUND_CELL_POINTS)
            .map(|z| std_dev(z))
            .collect();
        Ok(ScanStats {
            frame,
            points: xyz.len(),
            class_points,
            class_remission,
            range_points,
            nodes,
            sc_occupancy: occupied.len() as f64 / (rings * sectors) as f64,
            sc_mean_height: mean(&occupied),
            ground_roughness: mean(&spreads),
        })
    }
}

/// The mean of `values` (0 for none).
fn mean(values: &[f64]) -> f64 {
    if values.is_empty() {
        0.0
    } else {
        values.iter().sum::<f64>() / values.len() as f64
    }
}

/// The population standard deviation of `values`.
fn std_dev(values: &[f32]) -> f64 {
    let values: Vec<f64> = values.iter().map(|&v| f64::from(v)).collect();
    let m = mean(&values);
    mean(&values.iter().map(|v| (v - m) * (v - m)).collect::<Vec<_>>()).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use semgraph::{Label, Scan};

    #[test]
    fn statistics_of_a_scan_known_in_closed_form() {
        // Five road points in one ground cell 5 m out, at heights 0, 0.2, 0, 0.2 and 0.1
        // (spread sqrt(0.008)), and two car points 50 m out; remissions 0.1 and 0.5.
        let road = Label::new(40, 0);
        let car = Label::new(10, 0);
        let mut xyz = vec![[5.2, 0.1, 0.0], [5.4, 0.2, 0.2], [5.6, 0.3, 0.0]];
        xyz.extend([
            [5.8, 0.3, 0.2],
            [5.5, 0.2, 0.1],
            [50.0, 0.0, 0.5],
            [50.2, 0.0, 0.5],
        ]);
        let scan = LabelledScan {
            scan: Scan {
                remission: vec![0.1, 0.1, 0.1, 0.1, 0.1, 0.5, 0.5],
                xyz,
            },
            labels: vec![road, road, road, road, road, car, car],
            dropped_non_finite: 0,
        };
        let stats = ScanStats::of(3, &scan, &ClassMap::semantic_kitti()).unwrap();
        assert_eq!(stats.points, 7);
        assert_eq!(stats.class_points["road"], 5);
        assert_eq!(stats.class_points["car"], 2);
        assert!((stats.class_remission["car"] - 0.5).abs() < 1e-6);
        assert_eq!(stats.range_points, vec![5, 0, 0, 2, 0]);
        assert!((stats.ground_roughness - 0.008f64.sqrt()).abs() < 1e-6);
        // Two Scan Context bins: heights 2.2 (the road's highest) and 2.5 (the car).
        assert!((stats.sc_occupancy - 2.0 / 1200.0).abs() < 1e-12);
        assert!((stats.sc_mean_height - 2.35).abs() < 1e-6, "{stats:?}");
    }
}
