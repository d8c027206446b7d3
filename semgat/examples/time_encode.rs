//! Quick timing of encoding (development aid).
#[path = "../benches/common.rs"]
mod common;
use burn::prelude::*;
use semgat::{CpuBackend, GraphBatch, ModelConfig};
fn t<R>(name: &str, f: impl Fn() -> R) -> R {
    let reps = 3;
    let s = std::time::Instant::now();
    let mut r = None;
    for _ in 0..reps {
        r = Some(f());
    }
    println!(
        "{name}: {:.1} ms",
        s.elapsed().as_secs_f64() * 1e3 / reps as f64
    );
    r.unwrap()
}
fn main() {
    let device = Default::default();
    let config = ModelConfig::paper();
    let model = config.init::<CpuBackend>(&device);
    let inputs = common::random_inputs(64, 50, 50, 1);
    let refs: Vec<_> = inputs.iter().collect();
    let batch = GraphBatch::<CpuBackend>::new(&refs, config.encoder.geometry, &device).unwrap();
    let e = &model.encoder;
    t("all", || e.forward(&batch).into_data());
    t("geometry", || {
        e.geometry
            .as_ref()
            .unwrap()
            .forward(batch.geometry.clone().unwrap())
            .into_data()
    });
    t("centroid", || {
        e.centroid.forward(batch.centroid.clone()).into_data()
    });
    t("semantic", || {
        e.semantic.forward(batch.one_hot.clone()).into_data()
    });
    let x: Tensor<CpuBackend, 3> =
        Tensor::random([64, 50, 96], burn::tensor::Distribution::Default, &device);
    t("fusion attention", || {
        e.fusion_attention
            .as_ref()
            .unwrap()
            .forward(x.clone())
            .into_data()
    });
    let x: Tensor<CpuBackend, 3> =
        Tensor::random([64, 50, 32], burn::tensor::Distribution::Default, &device);
    t("pooling", || e.pooling.forward(x.clone()).into_data());
    let h: Tensor<CpuBackend, 2> =
        Tensor::random([3200, 64], burn::tensor::Distribution::Default, &device);
    let w: Tensor<CpuBackend, 2> =
        Tensor::random([64, 64], burn::tensor::Distribution::Default, &device);
    t("matmul 3200x64x64", || {
        h.clone().matmul(w.clone()).into_data()
    });
    let idx = Tensor::<CpuBackend, 1, Int>::from_data(
        TensorData::new(
            (0..32000i64).map(|i| (i * 7) % 3200).collect::<Vec<_>>(),
            [32000],
        ),
        &device,
    );
    t("select 32000x64", || {
        h.clone().select(0, idx.clone()).into_data()
    });
    let big: Tensor<CpuBackend, 4> = Tensor::random(
        [3200, 10, 16, 4],
        burn::tensor::Distribution::Default,
        &device,
    );
    let al: Tensor<CpuBackend, 4> = Tensor::random(
        [3200, 10, 16, 1],
        burn::tensor::Distribution::Default,
        &device,
    );
    t("mul bcast 2M", || (big.clone() * al.clone()).into_data());
    t("mul+sum 2M", || {
        (big.clone() * al.clone()).sum_dim(1).into_data()
    });
}
