//! Shared helpers: where `../shared` is, and the reference files.

use std::path::PathBuf;

/// The shared data folder (`SEMLOOP_SHARED`, else `<workspace>/../shared`), when present.
pub fn shared() -> Option<PathBuf> {
    semgraph::shared::shared_path_for_test("reference").map(|r| r.join(".."))
}

/// A file under `shared/reference/`, when the shared folder is present.
pub fn reference(rel: &str) -> Option<PathBuf> {
    shared().map(|s| s.join("reference").join(rel))
}

/// The released checkpoints and the pairs the published code scored with each, under
/// `shared/reference/`.
pub const RELEASED: [(semgat::ModelKind, &str, &str); 2] = [
    (
        semgat::ModelKind::Slc,
        "checkpoints/slc_fusion_best.pth",
        "vectors/slc_fusion_pairs.json",
    ),
    (
        semgat::ModelKind::Sgpr,
        "checkpoints/sgpr_model.pth",
        "vectors/sgpr_pairs.json",
    ),
];

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use semgraph::ModelInput;

/// A random graph of `valid` nodes in `node_num` columns (12 classes), with a 33-value
/// descriptor per node when `fpfh`.
pub fn random_input(rng: &mut ChaCha8Rng, node_num: usize, valid: usize, fpfh: bool) -> ModelInput {
    let n = node_num;
    let mut input = ModelInput {
        node_num: n,
        valid,
        bbox: vec![0.0; 6 * n],
        centroid: vec![0.0; 3 * n],
        one_hot: vec![0.0; 12 * n],
        descriptor: fpfh.then(|| vec![0.0; 33 * n]),
    };
    for col in 0..valid {
        for axis in 0..3 {
            let c: f32 = rng.random_range(-20.0..20.0);
            let half: f32 = rng.random_range(0.2..2.0);
            input.centroid[axis * n + col] = c;
            input.bbox[2 * axis * n + col] = c - half;
            input.bbox[(2 * axis + 1) * n + col] = c + half;
        }
        input.one_hot[rng.random_range(0..12) * n + col] = 1.0;
        if let Some(d) = &mut input.descriptor {
            for row in 0..33 {
                d[row * n + col] = rng.random_range(0.0..1.0);
            }
        }
    }
    input
}

/// `input` with every centroid and box moved by up to `jitter` metres (a revisit).
pub fn jittered(rng: &mut ChaCha8Rng, input: &ModelInput, jitter: f32) -> ModelInput {
    let mut out = input.clone();
    let n = input.node_num;
    for col in 0..input.valid {
        for axis in 0..3 {
            let t: f32 = rng.random_range(-jitter..jitter);
            out.centroid[axis * n + col] += t;
            out.bbox[2 * axis * n + col] += t;
            out.bbox[(2 * axis + 1) * n + col] += t;
        }
    }
    out
}

/// A seeded generator.
pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

use burn::backend::Autodiff;
use burn::module::{Module, ModuleMapper, Param};
use burn::prelude::*;
use burn::tensor::DType;
use semgat::{CpuBackend, Model, ModelConfig};

type Train = Autodiff<CpuBackend>;

/// A copy of `model` (own running statistics) with every float tensor in float64.
pub fn to_f64(model: &Model<Train>, config: &ModelConfig) -> Model<Train> {
    let mut copy = config
        .init::<Train>(&Default::default())
        .load_record(model.clone().into_record())
        .map(&mut ToF64);
    copy.encoder.dropout = model.encoder.dropout;
    let e = &copy.encoder;
    let layers = [
        &e.geometry,
        &Some(e.centroid.clone()),
        &Some(e.semantic.clone()),
    ];
    let mut norms: Vec<_> = layers
        .into_iter()
        .flatten()
        .flat_map(|b| b.layers.iter().map(|l| l.norm.clone()))
        .collect();
    norms.extend(e.fusion_conv.as_ref().map(|c| c.norm.clone()));
    for norm in norms {
        for state in [&norm.running_mean, &norm.running_var] {
            state.update(state.value().cast(DType::F64));
        }
    }
    copy
}

/// Casts every parameter of a module to float64.
struct ToF64;

impl ModuleMapper<Train> for ToF64 {
    fn map_float<const D: usize>(
        &mut self,
        param: Param<Tensor<Train, D>>,
    ) -> Param<Tensor<Train, D>> {
        let grad = param.is_require_grad();
        param.map(|t| {
            let t = t.cast(DType::F64).detach();
            if grad { t.require_grad() } else { t }
        })
    }
}

/// A model of `config` whose weights come from `seed` alone (burn's own initialisers draw
/// from the backend's process-wide generator, which tests running in parallel share): every
/// weight outside the batch norms uniform in `±sqrt(1.5 / (fan_in + fan_out))`, half of
/// Xavier's bound so that random models seldom saturate the score's sigmoid.
pub fn seeded_model(config: &ModelConfig, seed: u64) -> Model<Train> {
    config
        .init::<Train>(&Default::default())
        .map(&mut SeededInit {
            rng: ChaCha8Rng::seed_from_u64(seed),
            path: Vec::new(),
        })
}

struct SeededInit {
    rng: ChaCha8Rng,
    path: Vec<String>,
}

impl ModuleMapper<Train> for SeededInit {
    fn enter_module(&mut self, name: &str, _container: &str) {
        self.path.push(name.to_string());
    }

    fn exit_module(&mut self, _name: &str, _container: &str) {
        self.path.pop();
    }

    fn map_float<const D: usize>(
        &mut self,
        param: Param<Tensor<Train, D>>,
    ) -> Param<Tensor<Train, D>> {
        if self.path.iter().any(|p| p == "norm") {
            return param;
        }
        let dims = param.dims();
        let fan_out = dims[D - 1];
        let fan_in = if D > 1 { dims[D - 2] } else { 1 };
        let bound = (1.5 / (fan_in + fan_out) as f32).sqrt();
        let len: usize = dims.iter().product();
        let values: Vec<f32> = (0..len)
            .map(|_| self.rng.random_range(-bound..bound))
            .collect();
        param.map(|t| {
            Tensor::<Train, D>::from_data(TensorData::new(values, dims), &t.device())
                .detach()
                .require_grad()
        })
    }
}

/// Serialises the tests that run burn's autodiff: a `backward()` in one thread can free the
/// graph another thread is still building (tracel-ai/burn#5573), which loses a gradient.
/// Training itself runs one backward at a time; only tests run several at once.
pub fn autodiff_lock() -> std::sync::MutexGuard<'static, ()> {
    static LOCK: std::sync::Mutex<()> = std::sync::Mutex::new(());
    LOCK.lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}
