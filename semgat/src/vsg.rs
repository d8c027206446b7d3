//! VSG, verified semantic graphs: a loop detector built for true revisits. A query ranks
//! every stored scan by the landmark-distance signature of its semantic graph
//! ([`semgraph::landmark_signature`], unchanged when the car turns or drives the other way;
//! or, as an ablation, by the network's score on cached graph vectors); the best
//! [`VsgConfig::top_k`] are verified by matching the semantic graphs
//! ([`semgraph::match_graphs`]: the planar motion that lays the most landmarks of one on
//! landmarks of the same class of the other); and each candidate's score fuses them
//! ([`VsgConfig::fuse`]): the share of landmarks matched, times the chance that the two
//! scans are within the revisit radius given the distance the match measures (to a few
//! centimetres), plus a small share of the graph-attention network's score.

use crate::cached::{HostComparator, HostVectors};
use crate::model::Model;
use crate::{Error, Result};
use burn::prelude::Backend;
use semgraph::math::Iso3;
use semgraph::{
    GraphMatch, MatchConfig, SemanticGraph, SignatureConfig, landmark_signature, match_graphs,
    signature_similarity,
};
use serde::{Deserialize, Serialize};

/// What ranks a query's stored scans before verification.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Ranking {
    /// The similarity of the landmark-distance signatures.
    Signature,
    /// The network's score (the paper's comparison head on cached graph vectors).
    Network,
}

/// Settings of the detector.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct VsgConfig {
    /// What ranks the candidates.
    pub ranking: Ranking,
    /// The signature the ranking compares.
    pub signature: SignatureConfig,
    /// Candidates of a query verified, the best ranked first.
    pub top_k: usize,
    /// The graph matching of a verification.
    pub matching: MatchConfig,
    /// Landmark weight added to the lighter graph's before the matched share is taken
    /// ([`GraphMatch::overlap`]): a sparse scan must match more to count as a revisit.
    pub overlap_prior: f32,
    /// Two scans are the same place when their reference points are closer than this
    /// (metres): the protocols' 3 m.
    pub revisit_radius: f32,
    /// Whether the height between the two scans that the match measures counts in their
    /// distance: the protocols measure revisits in the horizontal plane, a SLAM run's false
    /// loops in 3-D.
    #[serde(default)]
    pub count_height: bool,
    /// How far off the distance a match measures is, one standard deviation (metres).
    pub distance_sigma: f32,
    /// The point whose distance defines a revisit, in the sensor frame (x, y; metres): the
    /// protocols measure between KITTI's cameras, about 0.27 m ahead of the LiDAR
    /// ([`VsgConfig::with_camera`] takes it from a calibration).
    pub reference: [f32; 2],
    /// The network's share of the fused score: it orders the candidates that the matching
    /// cannot tell apart (at most this much).
    pub network_weight: f32,
}

impl VsgConfig {
    /// The settings of this project's runs, on SemanticKITTI's node classes: candidates
    /// ranked by signature, the best 25 verified, a prior of 2, 3 m, a network share of
    /// 0.05, the KITTI camera (0.27 m ahead of the LiDAR) as reference, and a sigma of
    /// 0.05 m: the 90th percentile of the matches' distance errors on the training
    /// sequences of the generated and the KITTI-trajectory worlds (scans up to 3 m apart;
    /// 4-5 cm, the median 1-2 cm).
    pub fn semantic_kitti() -> VsgConfig {
        Self::for_node_classes(&semgraph::ClassMap::semantic_kitti())
    }

    /// The settings of [`VsgConfig::semantic_kitti`] on the node classes of `classes`, each
    /// weighed by its name ([`MatchConfig::for_node_classes`]).
    pub fn for_node_classes(classes: &semgraph::ClassMap) -> VsgConfig {
        VsgConfig {
            ranking: Ranking::Signature,
            signature: SignatureConfig::for_node_classes(classes),
            top_k: 25,
            matching: MatchConfig::for_node_classes(classes),
            overlap_prior: 2.0,
            revisit_radius: 3.0,
            count_height: false,
            distance_sigma: 0.05,
            reference: [0.27, 0.0],
            network_weight: 0.05,
        }
    }

    /// Checks the settings.
    ///
    /// # Errors
    /// [`Error::Setting`] naming the setting: no candidate, a radius or sigma that is not
    /// positive, a prior or weight that is negative or not finite.
    pub fn check(&self) -> Result<()> {
        let bad = |setting: &str, value: f32| {
            Err(Error::Setting {
                setting: setting.into(),
                reason: format!("{value} is out of range"),
            })
        };
        if self.top_k == 0 {
            return bad("top_k", 0.0);
        }
        if self.signature.bins == 0
            || !(self.signature.bin_width > 0.0 && self.signature.bin_width.is_finite())
        {
            return bad("signature", self.signature.bin_width);
        }
        for (setting, value) in [
            ("revisit_radius", self.revisit_radius),
            ("distance_sigma", self.distance_sigma),
        ] {
            if !(value > 0.0 && value.is_finite()) {
                return bad(setting, value);
            }
        }
        for (setting, value) in [
            ("overlap_prior", self.overlap_prior),
            ("network_weight", self.network_weight),
        ] {
            if !(value >= 0.0 && value.is_finite()) {
                return bad(setting, value);
            }
        }
        Ok(())
    }

    /// These settings with the camera of the calibration `lidar_to_camera` (KITTI's `Tr`)
    /// as the reference point.
    pub fn with_camera(self, lidar_to_camera: &Iso3) -> VsgConfig {
        let camera = lidar_to_camera.inverse().translation.vector;
        #[allow(clippy::cast_possible_truncation)] // centimetres in metres
        let reference = [camera.x as f32, camera.y as f32];
        VsgConfig { reference, ..self }
    }

    /// The distance between the reference points of two scans whose graphs `m` matched
    /// (the second's reference moved by the match, against the first's; with
    /// [`VsgConfig::count_height`], the height between them counted).
    pub fn distance(&self, m: &GraphMatch) -> f32 {
        let [px, py] = self.reference;
        let (sin, cos) = m.yaw.sin_cos();
        let [tx, ty] = m.translation;
        let planar = (cos * px - sin * py + tx - px).hypot(sin * px + cos * py + ty - py);
        if self.count_height {
            planar.hypot(m.height)
        } else {
            planar
        }
    }

    /// The fused score of a verified pair: `overlap * P(revisit | distance) + w * network`,
    /// with `P = Phi((radius - distance) / sigma)` (the standard normal's CDF).
    pub fn fuse(&self, m: GraphMatch, network: f32) -> Verified {
        let distance = self.distance(&m);
        let near = normal_cdf((self.revisit_radius - distance) / self.distance_sigma);
        Verified {
            score: m.overlap(self.overlap_prior) * near + self.network_weight * network,
            matching: m,
            network,
            distance,
        }
    }
}

/// A candidate's verification.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Verified {
    /// The fused score (higher: more likely a revisit).
    pub score: f32,
    /// The graph match.
    pub matching: GraphMatch,
    /// The network's score.
    pub network: f32,
    /// The distance of the reference points the match measures (metres).
    pub distance: f32,
}

/// The standard normal's cumulative distribution (Abramowitz and Stegun 7.1.26, error
/// 1.5e-7).
fn normal_cdf(x: f32) -> f32 {
    let z = f64::from(x) / std::f64::consts::SQRT_2;
    let t = 1.0 / (1.0 + 0.327_591_1 * z.abs());
    let poly = ((((1.061_405_429 * t - 1.453_152_027) * t + 1.421_413_741) * t - 0.284_496_736)
        * t
        + 0.254_829_592)
        * t;
    let erf = 1.0 - poly * (-z * z).exp();
    #[allow(clippy::cast_possible_truncation)] // a probability
    let p = (0.5 * (1.0 + if z >= 0.0 { erf } else { -erf })) as f32;
    p
}

/// The scans of a sequence ready for VSG: their graphs, their signatures, and their graph
/// vectors prepared for the host comparator.
pub struct VsgIndex {
    config: VsgConfig,
    comparator: HostComparator,
    vectors: HostVectors,
    graphs: Vec<SemanticGraph>,
    /// `signatures[k * len .. (k + 1) * len]`: scan `k`'s signature.
    signatures: Vec<f32>,
}

impl VsgIndex {
    /// Indexes `graphs` with their graph `vectors` (the same order) under `model`'s
    /// comparison head.
    ///
    /// # Errors
    /// [`Error::Setting`] for settings that do not check; [`Error::Input`] when the counts
    /// differ or a vector is not of the comparator's size.
    pub fn new<B: Backend>(
        model: &Model<B>,
        config: VsgConfig,
        graphs: Vec<SemanticGraph>,
        vectors: &[Vec<f32>],
        device: &B::Device,
    ) -> Result<VsgIndex> {
        config.check()?;
        if graphs.len() != vectors.len() {
            return Err(Error::Input(format!(
                "{} graphs for {} graph vectors",
                graphs.len(),
                vectors.len()
            )));
        }
        let signatures = graphs
            .iter()
            .flat_map(|g| landmark_signature(g, &config.signature))
            .collect();
        Ok(VsgIndex {
            comparator: model.comparator.to_host()?,
            vectors: model.comparator.prepare_host(vectors, device)?,
            config,
            graphs,
            signatures,
        })
    }

    /// The workload of VSG's speed figures (its criterion bench and `xtask bench`): `scans`
    /// seeded random graphs of 40 nodes of every class within 40 m, with random graph
    /// vectors, indexed under `model`'s comparison head and
    /// [`VsgConfig::semantic_kitti`].
    ///
    /// # Errors
    /// As [`VsgIndex::new`].
    pub fn synthetic<B: Backend>(
        model: &Model<B>,
        scans: usize,
        device: &B::Device,
    ) -> Result<VsgIndex> {
        let graphs = semgraph::synthetic::random_graphs(scans, 40, 3);
        let vectors = semgraph::synthetic::random_vectors(scans, 32, 4);
        VsgIndex::new(model, VsgConfig::semantic_kitti(), graphs, &vectors, device)
    }

    /// Scan `k`'s signature.
    fn signature(&self, k: usize) -> &[f32] {
        let len = self.config.signature.len();
        &self.signatures[k * len..(k + 1) * len]
    }

    /// The signature similarity of `query` to each of the first `stored` scans.
    ///
    /// # Errors
    /// [`Error::Input`] when `query` is not indexed.
    pub fn signature_scores(&self, query: usize, stored: usize) -> Result<Vec<f32>> {
        if query >= self.len() {
            return Err(Error::Input(format!(
                "scan {query} of {} indexed",
                self.len()
            )));
        }
        let q = self.signature(query);
        Ok((0..stored.min(self.len()))
            .map(|k| signature_similarity(q, self.signature(k)))
            .collect())
    }

    /// Scans indexed.
    pub fn len(&self) -> usize {
        self.graphs.len()
    }

    /// Whether no scan is indexed.
    pub fn is_empty(&self) -> bool {
        self.graphs.is_empty()
    }

    /// The network's score of `query` (first) against every indexed scan.
    ///
    /// # Errors
    /// [`Error::Input`] when `query` is not indexed.
    pub fn network_scores(&self, query: usize) -> Result<Vec<f32>> {
        let q = self.comparator.query(&self.vectors, query)?;
        let mut scores = vec![0.0; self.vectors.len()];
        self.comparator.score_into(&q, &self.vectors, &mut scores)?;
        Ok(scores)
    }

    /// Verifies `candidate` for `query`, `network` being the network's score of the pair.
    ///
    /// # Errors
    /// [`Error::Input`] when either is not indexed.
    pub fn verify(&self, query: usize, candidate: usize, network: f32) -> Result<Verified> {
        let graph = |k: usize| {
            self.graphs
                .get(k)
                .ok_or_else(|| Error::Input(format!("scan {k} of {} indexed", self.graphs.len())))
        };
        let m = match_graphs(graph(query)?, graph(candidate)?, &self.config.matching);
        Ok(self.config.fuse(m, network))
    }

    /// The verified candidates of `query` among the first `stored` indexed scans: the best
    /// [`VsgConfig::top_k`] by the [`Ranking`], verified, best fused score first (equal
    /// scores: the earlier scan).
    ///
    /// # Errors
    /// [`Error::Input`] when `query` is not indexed or `stored` exceeds the index.
    pub fn query(&self, query: usize, stored: usize) -> Result<Vec<(usize, Verified)>> {
        if stored > self.len() {
            return Err(Error::Input(format!(
                "{stored} stored scans of {} indexed",
                self.len()
            )));
        }
        let network = self.network_scores(query)?;
        let rank = match self.config.ranking {
            Ranking::Network => network[..stored].to_vec(),
            Ranking::Signature => self.signature_scores(query, stored)?,
        };
        let mut ranked: Vec<usize> = (0..stored).collect();
        let best_first = |a: &usize, b: &usize| rank[*b].total_cmp(&rank[*a]).then(a.cmp(b));
        let k = self.config.top_k.min(stored);
        if k < stored {
            ranked.select_nth_unstable_by(k, best_first);
            ranked.truncate(k);
        }
        let mut verified = ranked
            .into_iter()
            .map(|c| Ok((c, self.verify(query, c, network[c])?)))
            .collect::<Result<Vec<_>>>()?;
        verified.sort_by(|a, b| b.1.score.total_cmp(&a.1.score).then(a.0.cmp(&b.0)));
        Ok(verified)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn matched(share: f32, yaw: f32, translation: [f32; 2]) -> GraphMatch {
        GraphMatch {
            matched: 10,
            matched_weight: share * 10.0,
            total_weight: [10.0, 12.0],
            yaw,
            translation,
            height: 0.0,
        }
    }

    #[test]
    fn the_fused_score_is_known_in_closed_form() {
        let config = VsgConfig {
            overlap_prior: 0.0,
            reference: [0.0, 0.0],
            ..VsgConfig::semantic_kitti()
        };
        // Everything matched, 1 m apart: overlap 1, P = Phi((3 - 1) / 0.05) = Phi(40) = 1.
        let near = config.fuse(matched(1.0, 0.0, [1.0, 0.0]), 0.4);
        assert!((near.score - (1.0 + 0.05 * 0.4)).abs() < 1e-6, "{near:?}");
        assert_eq!(near.distance, 1.0);
        // At the radius the chance is one half; one sigma inside, Phi(1); 20 m away, none.
        let edge = config.fuse(matched(0.5, 0.0, [0.0, 3.0]), 0.0);
        assert!((edge.score - 0.25).abs() < 1e-6, "{edge:?}");
        let inside = config.fuse(matched(1.0, 0.0, [0.0, 2.95]), 0.0);
        assert!((inside.score - 0.841_344_7).abs() < 1e-5, "{inside:?}");
        let far = config.fuse(matched(0.9, 0.0, [20.0, 0.0]), 0.0);
        assert!(far.score < 1e-6, "{far:?}");
        // The reference point 0.27 m ahead of the sensor of a scan turned by 180 degrees
        // and moved 0.54 m forward lies on the other's: the two cameras are at one spot.
        let kitti = VsgConfig::semantic_kitti();
        let turned = kitti.distance(&matched(1.0, std::f32::consts::PI, [0.54, 0.0]));
        assert!(turned.abs() < 1e-5, "{turned}");
        let standing = kitti.distance(&matched(1.0, std::f32::consts::PI, [0.0, 0.0]));
        assert!((standing - 0.54).abs() < 1e-5, "{standing}");
        // 3 m aside and 4 m up: 3 m in the plane, 5 m when the height counts.
        let above = GraphMatch {
            height: 4.0,
            ..matched(1.0, 0.0, [3.0, 0.0])
        };
        assert_eq!(config.distance(&above), 3.0);
        let in_3d = VsgConfig {
            count_height: true,
            ..config
        };
        assert_eq!(in_3d.distance(&above), 5.0);
        assert!(
            (normal_cdf(0.0) - 0.5).abs() < 1e-7 && (normal_cdf(1.0) - 0.841_344_7).abs() < 1e-6
        );
    }

    #[test]
    fn the_reference_is_the_calibrations_camera() {
        // The simulator's calibration: the camera 0.27 m ahead of the LiDAR, 0.08 m above.
        let text = "Tr: 0 -1 0 0 0 0 -1 -0.08 1 0 0 -0.27\n";
        let tr = semgraph::calib::calib_from_str(std::path::Path::new("calib.txt"), text).unwrap();
        let [x, y] = VsgConfig::semantic_kitti().with_camera(&tr).reference;
        assert!((x - 0.27).abs() < 1e-6 && y.abs() < 1e-6, "{x} {y}");
    }

    #[test]
    fn bad_settings_are_named() {
        let mut config = VsgConfig::semantic_kitti();
        config.top_k = 0;
        assert!(
            matches!(config.check(), Err(Error::Setting { setting, .. }) if setting == "top_k")
        );
        let mut config = VsgConfig::semantic_kitti();
        config.distance_sigma = f32::NAN;
        assert!(config.check().is_err());
        assert!(VsgConfig::semantic_kitti().check().is_ok());
    }
}
