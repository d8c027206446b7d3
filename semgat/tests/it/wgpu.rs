//! burn-wgpu against burn-ndarray (the `wgpu` feature; CI runs these under Mesa's software
//! Vulkan driver lavapipe): the released checkpoints' graph vectors and scores, one
//! training step's loss and gradients, and the error where wgpu finds no adapter.
//!
//! Each check runs both encoders: the fused kernels (the default; on wgpu they run on the
//! host, the comparison head and the loss on the device) and the burn tensor ops
//! (`Kernels::TensorOps`: every operation a wgpu kernel).

use crate::common::{RELEASED, reference, seeded_model};
use crate::gradients::{loss_and_grads, pairs, random_pairs, worst};
use burn::backend::Autodiff;
use burn::tensor::DType;
use semgat::inference::{load_checkpoint, read_pairs, score_pairs_with};
use semgat::{
    BackendJob, ComparatorConfig, CpuBackend, Device, EncoderConfig, Error, FusedBackend,
    GpuBackend, Kernels, ModelConfig, ModelKind, checkpoint,
};
use std::path::Path;

/// The bound of the issue: scores and vectors within 1e-4 of ndarray's.
const INFERENCE_BOUND: f64 = 1e-4;
/// Loss and gradients within 1e-3 relative of ndarray's.
const TRAINING_BOUND: f64 = 1e-3;

/// Scores and graph vectors (every pair's first graphs, then their second) of a released
/// checkpoint.
fn released_outputs<B: FusedBackend>(
    kind: ModelKind,
    checkpoint: &Path,
    pairs_file: &Path,
    kernels: Kernels,
) -> (Vec<f32>, Vec<f32>) {
    let device = Default::default();
    let (model, config) = load_checkpoint::<B>(kind, checkpoint, &device).unwrap();
    let inputs = read_pairs(pairs_file, &config.encoder.input_config()).unwrap();
    let out = score_pairs_with(&model, &config, &inputs, 16, kernels, &device).unwrap();
    let vectors = [out.graph_vectors_1, out.graph_vectors_2].concat().concat();
    (out.scores, vectors)
}

fn max_abs_difference(a: &[f32], b: &[f32]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| f64::from((x - y).abs()))
        .fold(0.0, f64::max)
}

#[test]
fn released_checkpoints_score_on_wgpu_as_on_ndarray() {
    for (kind, checkpoint, vectors) in RELEASED {
        let (Some(ckpt), Some(file)) = (reference(checkpoint), reference(vectors)) else {
            return;
        };
        for kernels in [Kernels::Fused, Kernels::TensorOps] {
            let (cpu_scores, cpu_vectors) =
                released_outputs::<CpuBackend>(kind, &ckpt, &file, kernels);
            let (gpu_scores, gpu_vectors) =
                released_outputs::<GpuBackend>(kind, &ckpt, &file, kernels);
            let (ds, dv) = (
                max_abs_difference(&gpu_scores, &cpu_scores),
                max_abs_difference(&gpu_vectors, &cpu_vectors),
            );
            eprintln!(
                "{checkpoint}, {kernels:?}: {} pairs, wgpu against ndarray: scores within \
                 {ds:.2e}, vectors within {dv:.2e}",
                cpu_scores.len()
            );
            assert!(
                ds <= INFERENCE_BOUND,
                "{checkpoint} {kernels:?}: scores off by {ds}"
            );
            assert!(
                dv <= INFERENCE_BOUND,
                "{checkpoint} {kernels:?}: vectors off by {dv}"
            );
            // The scores tell pairs apart (a constant output would also agree).
            let spread = cpu_scores.iter().fold(0f32, |m, s| m.max(*s))
                - cpu_scores.iter().fold(1f32, |m, s| m.min(*s));
            assert!(
                spread > 0.5,
                "{checkpoint}: scores spread over {spread} only"
            );
        }
    }
}

/// One training step (forward, binary cross-entropy, backward) of the same weights on the
/// same pairs, on both backends: the loss and every parameter's gradient.
fn check_training_step(config: &ModelConfig, kernels: Kernels) {
    let _autodiff = crate::common::autodiff_lock();
    let cpu_model = seeded_model(config, 3);
    let dir = tempfile::tempdir().unwrap();
    let stem = dir.path().join("model");
    checkpoint::save(&cpu_model, config, &stem).unwrap();
    let (gpu_model, _) =
        checkpoint::load::<Autodiff<GpuBackend>>(&stem, &Default::default()).unwrap();
    let list = random_pairs(config, 4, 8);
    let batch = pairs(&list);
    let (cpu_loss, cpu_grads) =
        loss_and_grads(&cpu_model, config, &batch, kernels, None, DType::F32);
    let (gpu_loss, gpu_grads) =
        loss_and_grads(&gpu_model, config, &batch, kernels, None, DType::F32);
    let loss_error = (gpu_loss - cpu_loss).abs() / cpu_loss.abs();
    let (grad_error, at) = worst(&gpu_grads, &cpu_grads);
    let counted = cpu_grads.iter().filter(|(_, g)| g.is_some()).count();
    eprintln!(
        "training step, {kernels:?}: loss {gpu_loss:.7} on wgpu, {cpu_loss:.7} on ndarray \
         ({loss_error:.2e} relative); {counted} gradients, the worst {grad_error:.2e} relative \
         ({at})"
    );
    assert!(counted >= 20, "only {counted} parameters have gradients");
    assert!(loss_error <= TRAINING_BOUND, "loss off by {loss_error:.3e}");
    assert!(
        grad_error <= TRAINING_BOUND,
        "{at}: gradient off by {grad_error:.3e}"
    );
}

#[test]
fn a_training_step_on_wgpu_matches_ndarray() {
    check_training_step(&ModelConfig::paper(), Kernels::Fused);
}

#[test]
fn a_training_step_of_wgpu_kernels_matches_ndarray() {
    // A small model: every burn op compiles a shader on first use, which lavapipe does on
    // the CPU.
    let config = ModelConfig::new(
        EncoderConfig::paper().with_node_num(16).with_k(5),
        ComparatorConfig::paper(),
    );
    check_training_step(&config, Kernels::TensorOps);
}

/// Counts the paper model's parameters (a job that needs a device).
struct CountParameters;

impl BackendJob for CountParameters {
    type Output = usize;
    fn run<B: FusedBackend>(self, device: &B::Device) -> usize {
        use burn::module::Module;
        ModelConfig::paper().init::<B>(device).num_params()
    }
}

#[test]
fn a_device_runs_a_job_on_its_backend() {
    let described = Device::Wgpu
        .describe()
        .expect("a wgpu adapter (lavapipe in CI)");
    eprintln!("{described}");
    assert_eq!(Device::Wgpu.run(CountParameters).unwrap(), 101_649);
    assert_eq!(Device::Cpu.run(CountParameters).unwrap(), 101_649);
}

/// Set in the child process of the next test, which sees no Vulkan driver.
const CHILD: &str = "SEMGAT_TEST_NO_ADAPTER";

#[test]
fn without_an_adapter_wgpu_is_a_typed_error_not_a_panic() {
    if std::env::var_os(CHILD).is_some() {
        let err = Device::Wgpu.run(CountParameters).unwrap_err();
        assert!(matches!(err, Error::Device(_)), "{err:?}");
        assert!(err.to_string().contains("no Vulkan adapter"), "{err}");
        return;
    }
    // The adapter is probed once per process: ask in a fresh one, where the Vulkan loader
    // finds no driver manifest.
    let out = std::process::Command::new(std::env::current_exe().unwrap())
        .args([
            "--exact",
            "wgpu::without_an_adapter_wgpu_is_a_typed_error_not_a_panic",
            "--nocapture",
        ])
        .env(CHILD, "1")
        .env("VK_ICD_FILENAMES", "/nonexistent.json")
        .env("VK_DRIVER_FILES", "/nonexistent.json")
        .output()
        .unwrap();
    let log =
        String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "the child failed:\n{log}");
    assert!(log.contains("1 passed"), "the child ran no test:\n{log}");
}
