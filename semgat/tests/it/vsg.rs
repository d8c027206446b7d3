//! VSG on constructed places: a reversed revisit it finds and the paper's released model
//! misses, a false candidate its verification rejects, and a pair whose score and motion are
//! known in closed form.

use crate::common::reference;
use semgat::inference::load_checkpoint;
use semgat::vsg::{VsgConfig, VsgIndex};
use semgat::{CpuBackend, Model, ModelConfig, ModelKind, score_pairs};
use semgraph::{
    InputConfig, ModelInput, Node, SemanticGraph, SignatureConfig, landmark_signature,
    signature_similarity,
};

/// A place's objects: trunks, poles and signs beside a road, building and vegetation blocks
/// (SemanticKITTI node classes), `(class, x, y, z)` in a world frame, seeded.
fn place(seed: u64) -> Vec<(u8, [f32; 3])> {
    let mut state = seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1;
    let mut unit = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state % 10_000) as f32 / 10_000.0
    };
    (0..30)
        .map(|k| {
            let class = [8u8, 10, 11, 5, 7][k % 5];
            let side = if unit() < 0.5 { -1.0 } else { 1.0 };
            (
                class,
                [
                    80.0 * unit() - 40.0,
                    side * (5.0 + 15.0 * unit()),
                    3.0 * unit(),
                ],
            )
        })
        .collect()
}

/// The graph of `place` seen from `(x, y)` with the sensor turned by `yaw` radians.
fn seen(place: &[(u8, [f32; 3])], x: f32, y: f32, yaw: f32) -> SemanticGraph {
    let (s, c) = (-yaw).sin_cos();
    SemanticGraph {
        nodes: place
            .iter()
            .map(|&(class, [px, py, pz])| {
                let (u, v) = (px - x, py - y);
                Node::centred_box(class, [c * u - s * v, s * u + c * v, pz], [0.3; 3], 60)
            })
            .collect(),
        ..Default::default()
    }
}

/// The mirror image of a graph (y -> -y): every distance between its nodes kept, so its
/// signature is the same, but no rigid motion lays it on the original.
fn mirrored(graph: &SemanticGraph) -> SemanticGraph {
    SemanticGraph {
        nodes: graph
            .nodes
            .iter()
            .map(|n| {
                Node::centred_box(
                    n.class,
                    [n.centroid.x, -n.centroid.y, n.centroid.z],
                    [0.3; 3],
                    60,
                )
            })
            .collect(),
        ..Default::default()
    }
}

/// An index of `graphs` with `model`'s comparison head (vectors of zeros: the network's
/// term is the same for every pair, so only the verification tells the pairs apart).
fn index(model: &Model<CpuBackend>, graphs: Vec<SemanticGraph>) -> VsgIndex {
    let vectors = vec![vec![0.0; 32]; graphs.len()];
    VsgIndex::new(
        model,
        VsgConfig::semantic_kitti(),
        graphs,
        &vectors,
        &Default::default(),
    )
    .unwrap()
}

#[test]
fn a_reversed_revisit_that_vsg_finds_and_the_released_model_misses() {
    let Some(checkpoint) = reference("checkpoints/slc_fusion_best.pth") else {
        return;
    };
    let device = Default::default();
    let (model, config) =
        load_checkpoint::<CpuBackend>(ModelKind::Slc, &checkpoint, &device).unwrap();
    // Scan 0 sees place A; scan 1 is place B; scan 2 sees A again, driven the other way,
    // 1 m on and 2 m aside (the cameras 2.05 m apart, inside the 3 m of a revisit).
    let (a, b) = (place(1), place(2));
    let graphs = vec![
        seen(&a, 0.0, 0.0, 0.0),
        seen(&b, 0.0, 0.0, 0.0),
        seen(&a, 1.0, 2.0, std::f32::consts::PI),
    ];
    let input = InputConfig {
        node_num: config.encoder.node_num,
        num_classes: config.encoder.num_classes,
    };
    let inputs: Vec<ModelInput> = graphs
        .iter()
        .map(|g| ModelInput::from_graph(g, &input, 0))
        .collect();
    let released = score_pairs(
        &model,
        &config,
        &[
            (inputs[2].clone(), inputs[0].clone()),
            (inputs[2].clone(), inputs[1].clone()),
        ],
        2,
        &device,
    )
    .unwrap()
    .scores;
    // The released model scores the revisit no higher than another place.
    assert!(
        released[0] <= released[1] + 0.05,
        "released: revisit {}, other place {}",
        released[0],
        released[1]
    );
    let vsg = index(&model, graphs);
    let found = vsg.query(2, 2).unwrap();
    assert_eq!(found[0].0, 0, "{found:?}");
    assert!(
        found[0].1.score > 0.5 && found[1].1.score < 0.1,
        "{found:?}"
    );
}

#[test]
fn a_mirrored_place_has_the_signature_of_the_place_and_fails_its_verification() {
    let device = Default::default();
    let model = ModelConfig::paper().init::<CpuBackend>(&device);
    let here = seen(&place(3), 0.0, 0.0, 0.0);
    let mirror = mirrored(&here);
    let config = SignatureConfig::semantic_kitti();
    let similarity = signature_similarity(
        &landmark_signature(&here, &config),
        &landmark_signature(&mirror, &config),
    );
    assert!((similarity - 1.0).abs() < 1e-5, "{similarity}");
    let vsg = index(&model, vec![here.clone(), mirror, here]);
    let mirrored = vsg.verify(0, 1, 0.0).unwrap();
    let same = vsg.verify(0, 2, 0.0).unwrap();
    assert!(same.score > 0.8, "{same:?}");
    assert!(
        mirrored.score < 0.3 && mirrored.matching.matched < 10,
        "{mirrored:?}"
    );
}

#[test]
fn a_pair_known_in_closed_form() {
    // Ten poles at places with no symmetry; the second scan sees them from (1, 2) turned
    // by 90 degrees, so that the match moves it by yaw 90 degrees and translation (1, 2),
    // every pole matched. The reference point (0.27, 0) of the second lands at
    // (1, 2 + 0.27), the first's stays at (0.27, 0): 2.385 m apart. Overlap 10 / (10 + 2)
    // (prior 2); P = Phi((3 - 2.385) / 0.05) = 1 to six digits; the network term 0.05
    // times its score.
    let device = Default::default();
    let model = ModelConfig::paper().init::<CpuBackend>(&device);
    let poles: Vec<(u8, [f32; 3])> = place(4)
        .into_iter()
        .take(10)
        .map(|(_, centroid)| (10u8, centroid))
        .collect();
    let graphs = vec![
        seen(&poles, 0.0, 0.0, 0.0),
        seen(&poles, 1.0, 2.0, std::f32::consts::FRAC_PI_2),
    ];
    let vsg = index(&model, graphs);
    let v = vsg.verify(0, 1, 0.6).unwrap();
    assert_eq!(v.matching.matched, 10);
    assert!(
        (v.matching.yaw - std::f32::consts::FRAC_PI_2).abs() < 1e-4,
        "{v:?}"
    );
    let [tx, ty] = v.matching.translation;
    assert!((tx - 1.0).abs() < 1e-4 && (ty - 2.0).abs() < 1e-4, "{v:?}");
    let distance = (0.73f32).hypot(2.27);
    assert!((v.distance - distance).abs() < 1e-4, "{v:?}");
    assert!((v.score - (10.0 / 12.0 + 0.05 * 0.6)).abs() < 1e-5, "{v:?}");
}
