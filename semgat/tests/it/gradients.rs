//! The fused kernels' gradients against the burn-op reference (`Kernels::TensorOps`), on
//! every parameter of the model: random weights over the ablation grid, dropout, and the
//! released checkpoints on the published graphs.
//!
//! The oracle is the burn-op path evaluated in float64 (parameters, inputs and masks cast):
//! the float32 burn-op path itself is off from it by up to a few 1e-4 on the first layers'
//! attention vectors (printed beside), so it cannot judge a 1e-4 tolerance.

use crate::common::{random_input, reference, rng, seeded_model, to_f64};
use crate::variants::grid;
use burn::backend::Autodiff;
use burn::module::{Module, ModuleVisitor, Param};
use burn::prelude::*;
use burn::tensor::DType;
use burn::tensor::backend::AutodiffBackend;
use semgat::inference::{load_checkpoint, read_pairs};
use semgat::training::binary_cross_entropy;
use semgat::{
    ComparatorConfig, CpuBackend, EncoderConfig, GraphBatch, Kernels, Model, ModelConfig, ModelKind,
};
use semgraph::ModelInput;

type Train = Autodiff<CpuBackend>;
/// Every float parameter's gradient (in float64) by path; `None` where it has none.
pub type Gradients = Vec<(String, Option<Vec<f64>>)>;

/// Every float parameter's gradient, by path.
struct Collect<'a, B: AutodiffBackend> {
    grads: &'a B::Gradients,
    path: Vec<String>,
    out: Gradients,
}

impl<B: AutodiffBackend> ModuleVisitor<B> for Collect<'_, B> {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<B, D>>) {
        let grad = param.grad(self.grads).map(|g| {
            g.into_data()
                .convert::<f64>()
                .to_vec::<f64>()
                .expect("float gradient")
        });
        self.out.push((self.path.join("."), grad));
    }

    fn enter_module(&mut self, name: &str, _container: &str) {
        self.path.push(name.to_string());
    }

    fn exit_module(&mut self, _name: &str, _container: &str) {
        self.path.pop();
    }
}

/// A batch of pairs: the first graphs, the second graphs (labelled 0, 1, 0, ...).
pub struct Pairs<'a> {
    first: Vec<&'a ModelInput>,
    second: Vec<&'a ModelInput>,
}

/// The loss of one batch and every parameter's gradient, with the inputs in `dtype`, on
/// the backend of `model` (its default device).
pub fn loss_and_grads<B: AutodiffBackend + semgat::FusedBackend>(
    model: &Model<B>,
    config: &ModelConfig,
    pairs: &Pairs<'_>,
    kernels: Kernels,
    seed: Option<u64>,
    dtype: DType,
) -> (f64, Gradients) {
    let device = Default::default();
    let batch = |graphs: &[&ModelInput]| {
        let g = GraphBatch::<B>::new(graphs, config.encoder.geometry, &device).unwrap();
        GraphBatch {
            geometry: g.geometry.map(|t| t.cast(dtype)),
            centroid: g.centroid.cast(dtype),
            one_hot: g.one_hot.cast(dtype),
        }
    };
    let (g1, g2) = (batch(&pairs.first), batch(&pairs.second));
    let labels: Vec<f32> = (0..pairs.first.len()).map(|i| (i % 2) as f32).collect();
    let (scores, _, _) = model.forward_with(&g1, &g2, kernels, seed);
    let targets = Tensor::<B, 1>::from_data(TensorData::new(labels, [pairs.first.len()]), &device)
        .cast(dtype);
    let loss = binary_cross_entropy(scores, targets);
    let value: f64 = loss.clone().into_scalar().elem();
    let grads = loss.backward();
    let mut collect = Collect {
        grads: &grads,
        path: Vec::new(),
        out: Vec::new(),
    };
    model.visit(&mut collect);
    (value, collect.out)
}

fn norm(v: impl Iterator<Item = f64>) -> f64 {
    v.map(|x| x * x).sum::<f64>().sqrt()
}

/// The largest relative error (in norm) of `got` against `want` over the parameters, and
/// where it is.
pub fn worst(got: &Gradients, want: &Gradients) -> (f64, String) {
    let mut worst = (0.0, String::new());
    for ((path, g), (_, w)) in got.iter().zip(want) {
        let (Some(g), Some(w)) = (g, w) else {
            assert!(
                g.is_none() && w.is_none(),
                "{path}: a gradient on one side only"
            );
            continue;
        };
        let scale = norm(w.iter().copied());
        assert!(scale > 0.0, "{path}: zero gradient");
        let err = norm(g.iter().zip(w).map(|(a, b)| a - b)) / scale;
        if err > worst.0 {
            worst = (err, path.clone());
        }
    }
    worst
}

/// Checks the fused gradients against the burn-op reference on one batch: the reference in
/// float64 is the oracle, the reference in float32 is shown beside it.
fn check(
    what: &str,
    model: &Model<Train>,
    config: &ModelConfig,
    pairs: &Pairs<'_>,
    seed: Option<u64>,
) {
    let (loss_f, fused) = loss_and_grads(model, config, pairs, Kernels::Fused, seed, DType::F32);
    let (loss_r, reference) =
        loss_and_grads(model, config, pairs, Kernels::TensorOps, seed, DType::F32);
    let exact_model = to_f64(model, config);
    let (loss_e, exact) = loss_and_grads(
        &exact_model,
        config,
        pairs,
        Kernels::TensorOps,
        seed,
        DType::F64,
    );
    let counted = exact.iter().filter(|(_, g)| g.is_some()).count();
    let (fe, fe_at) = worst(&fused, &exact);
    let (re, re_at) = worst(&reference, &exact);
    let (fr, _) = worst(&fused, &reference);
    eprintln!(
        "{what}: loss {loss_f:.8} (fused) {loss_r:.8} (reference f32) {loss_e:.8} (reference f64); \
         {counted} parameters; worst relative gradient error vs f64: fused {fe:.2e} ({fe_at}), \
         f32 reference {re:.2e} ({re_at}); fused vs f32 reference {fr:.2e}"
    );
    assert!(
        counted >= 20,
        "{what}: only {counted} parameters have gradients"
    );
    // (Against float32: BCE's clamp at 1 - 1e-7 rounds differently in float64.)
    assert!(
        (loss_f - loss_r).abs() <= 1e-5 * loss_r.abs().max(1.0),
        "{what}: loss {loss_f} vs {loss_r}"
    );
    // Within 1e-4 of the float64 oracle, or, when a near-tie in a node's neighbour ranking
    // resolves differently in float64 (which moves the float32 reference just as far), no
    // further from it than the float32 burn-op path.
    assert!(
        fe <= 1e-4 || fe <= 1.1 * re,
        "{what}: {fe_at} gradient off by {fe:.3e} relative (float32 reference: {re:.3e})"
    );
}

/// `count` pairs of random graphs that fit `config`.
pub fn random_pairs(
    config: &ModelConfig,
    seed: u64,
    count: usize,
) -> Vec<(ModelInput, ModelInput)> {
    let mut r = rng(seed);
    let n = config.encoder.node_num;
    (0..count)
        .map(|i| {
            (
                random_input(&mut r, n, n - i % 3, true),
                random_input(&mut r, n, n - (i + 1) % 3, true),
            )
        })
        .collect()
}

/// The pairs of `list` as a batch.
pub fn pairs(list: &[(ModelInput, ModelInput)]) -> Pairs<'_> {
    Pairs {
        first: list.iter().map(|p| &p.0).collect(),
        second: list.iter().map(|p| &p.1).collect(),
    }
}

#[test]
fn fused_gradients_match_the_reference_on_every_variant() {
    let _autodiff = crate::common::autodiff_lock();
    for (i, config) in grid().into_iter().enumerate() {
        let model = seeded_model(&config, i as u64);
        let list = random_pairs(&config, 10 + i as u64, 4);
        check(
            &format!("variant {i}"),
            &model,
            &config,
            &pairs(&list),
            None,
        );
    }
}

#[test]
fn fused_dropout_draws_the_reference_masks() {
    let _autodiff = crate::common::autodiff_lock();
    for config in [
        ModelConfig::new(
            EncoderConfig::paper()
                .with_node_num(16)
                .with_k(5)
                .with_dropout(0.2),
            ComparatorConfig::paper(),
        ),
        ModelConfig::new(
            EncoderConfig::sgpr()
                .with_node_num(16)
                .with_k(5)
                .with_dropout(0.2),
            ComparatorConfig::sgpr(),
        ),
    ] {
        let model = seeded_model(&config, 21);
        let list = random_pairs(&config, 1, 4);
        let batch = pairs(&list);
        check("dropout 0.2", &model, &config, &batch, Some(77));
        // The masks change the function, and another seed draws other masks.
        let loss =
            |seed| loss_and_grads(&model, &config, &batch, Kernels::Fused, seed, DType::F32).0;
        let (a, b, c) = (loss(Some(77)), loss(Some(78)), loss(None));
        assert!(a != b && a != c && b != c, "losses {a} {b} {c}");
    }
}

/// The released checkpoint of `kind` on the first 16 published pairs.
fn check_checkpoint(kind: ModelKind, checkpoint: &str, file: &str, dropout: f64) {
    let (Some(ckpt), Some(file)) = (reference(checkpoint), reference(file)) else {
        return;
    };
    let device = Default::default();
    let (mut model, config) = load_checkpoint::<Train>(kind, &ckpt, &device).unwrap();
    model.encoder.dropout = dropout;
    let inputs = read_pairs(&file, &config.encoder.input_config()).unwrap();
    let seed = (dropout > 0.0).then_some(5);
    check(
        &format!("{checkpoint}, dropout {dropout}"),
        &model,
        &config,
        &pairs(&inputs[..16]),
        seed,
    );
}

#[test]
fn fused_gradients_match_the_reference_on_the_released_paper_model() {
    let _autodiff = crate::common::autodiff_lock();
    check_checkpoint(
        ModelKind::Slc,
        "checkpoints/slc_fusion_best.pth",
        "vectors/slc_fusion_pairs.json",
        0.0,
    );
    check_checkpoint(
        ModelKind::Slc,
        "checkpoints/slc_fusion_best.pth",
        "vectors/slc_fusion_pairs.json",
        0.05,
    );
}

#[test]
fn fused_gradients_match_the_reference_on_the_released_sgpr_model() {
    let _autodiff = crate::common::autodiff_lock();
    check_checkpoint(
        ModelKind::Sgpr,
        "checkpoints/sgpr_model.pth",
        "vectors/sgpr_pairs.json",
        0.0,
    );
}

/// The kernels on every SIMD tier this CPU has (`semgat::simd`): the same loss, gradients
/// (dropout included), vectors and cached scores, bit for bit.
#[test]
fn every_simd_tier_gives_the_same_bits() {
    use semgat::simd::{SimdTier, set_simd_cap, simd_tier};
    let _autodiff = crate::common::autodiff_lock();
    let configs = grid();
    let config = &configs[0];
    let model = seeded_model(config, 41);
    let list = random_pairs(config, 42, 4);
    let host = model.comparator.to_host().unwrap();
    let stored = crate::cached::random_vectors(29, config.comparator.vector_size, 3.0);
    let run = || {
        let (loss, grads) = loss_and_grads(
            &model,
            config,
            &pairs(&list),
            Kernels::Fused,
            Some(7),
            DType::F32,
        );
        let db = model
            .comparator
            .prepare_host(&stored, &Default::default())
            .unwrap();
        let mut scores = vec![0f32; stored.len()];
        host.score_into(&host.query(&db, 2).unwrap(), &db, &mut scores)
            .unwrap();
        (
            loss.to_bits(),
            grads,
            scores.iter().map(|s| s.to_bits()).collect::<Vec<_>>(),
        )
    };
    let mut tiers = Vec::new();
    for tier in SimdTier::ALL.into_iter().filter(|t| t.is_available()) {
        set_simd_cap(Some(tier));
        assert_eq!(simd_tier(), tier);
        tiers.push((tier, run()));
    }
    set_simd_cap(None);
    eprintln!(
        "tiers compared: {:?}",
        tiers.iter().map(|(t, _)| t.name()).collect::<Vec<_>>()
    );
    let (_, baseline) = &tiers[0];
    for (tier, got) in &tiers[1..] {
        assert_eq!(got.0, baseline.0, "{tier:?}: loss");
        for ((path, g), (_, b)) in got.1.iter().zip(&baseline.1) {
            let bits = |v: &Option<Vec<f64>>| {
                v.as_ref()
                    .map(|v| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>())
            };
            assert_eq!(bits(g), bits(b), "{tier:?}: gradient of {path}");
        }
        assert_eq!(got.2, baseline.2, "{tier:?}: cached scores");
    }
}
