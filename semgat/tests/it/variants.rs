//! Every configuration of the ablation grid runs forward and backward; the fused inference
//! kernels compute what the tensor ops compute.

use crate::common::{random_input, rng};
use burn::backend::Autodiff;
use burn::prelude::*;
use semgat::training::binary_cross_entropy;
use semgat::{
    ComparatorConfig, Conv, CpuBackend, EdgeOrder, EncoderConfig, Fusion, Geometry, GraphBatch,
    Kernels, ModelConfig, PoolingKind,
};
use semgraph::ModelInput;

type Train = Autodiff<CpuBackend>;

/// The ablation grid at a small size, and a few other sizes.
pub fn grid() -> Vec<ModelConfig> {
    let mut configs = Vec::new();
    for conv in [Conv::Gat, Conv::EdgeConv] {
        for geometry in [None, Some(Geometry::BBox), Some(Geometry::Fpfh)] {
            for pooling in [PoolingKind::SelfAttention, PoolingKind::SimGnn] {
                for fusion in [Fusion::SelfAttention, Fusion::Conv] {
                    for diff in [true, false] {
                        let encoder = EncoderConfig::new()
                            .with_conv(conv)
                            .with_geometry(geometry)
                            .with_pooling(pooling)
                            .with_fusion(fusion)
                            .with_node_num(12)
                            .with_k(4);
                        configs.push(ModelConfig::new(
                            encoder,
                            ComparatorConfig::new().with_diff(diff),
                        ));
                    }
                }
            }
        }
    }
    // Other sizes: node count, k, graph-vector size, edge order.
    configs.push(ModelConfig::new(
        EncoderConfig::new()
            .with_node_num(20)
            .with_k(6)
            .with_vector_size(16)
            .with_hidden(vec![32]),
        ComparatorConfig::new(),
    ));
    configs.push(ModelConfig::new(
        EncoderConfig::sgpr()
            .with_node_num(10)
            .with_edge_order(EdgeOrder::CentreFirst),
        ComparatorConfig::sgpr(),
    ));
    configs
}

/// `count` seeded random inputs of `config`'s size, with 0, 1 or 2 padded columns in turn.
fn inputs(config: &ModelConfig, seed: u64, count: usize) -> Vec<ModelInput> {
    let mut r = rng(seed);
    let n = config.encoder.node_num;
    (0..count)
        .map(|i| random_input(&mut r, n, n - i % 3, true))
        .collect()
}

fn batch<B: Backend>(config: &ModelConfig, seed: u64, device: &B::Device) -> GraphBatch<B> {
    let inputs = inputs(config, seed, 3);
    let refs: Vec<_> = inputs.iter().collect();
    GraphBatch::new(&refs, config.encoder.geometry, device).unwrap()
}

#[test]
fn every_variant_runs_forward_and_backward() {
    let _autodiff = crate::common::autodiff_lock();
    let device = Default::default();
    for config in grid() {
        let model = config.init::<Train>(&device);
        let (g1, g2) = (batch(&config, 1, &device), batch(&config, 2, &device));
        let labels = Tensor::<Train, 1>::from_floats([1.0, 0.0, 1.0], &device);
        let (scores, _, _) = model.forward(&g1, &g2);
        let loss = binary_cross_entropy(scores, labels);
        let value: f32 = loss.clone().into_scalar().elem();
        assert!(value.is_finite() && value > 0.0, "{config}: loss {value}");
        let grads = loss.backward();
        // The first layer of the centroid branch gets a finite, non-zero gradient.
        let layer = &model.encoder.centroid.layers[0];
        let grad = match (&layer.gat, &layer.edge) {
            (Some(gat), _) => gat.weights.grad(&grads).map(|g| g.abs().sum()),
            (_, Some(edge)) => edge.weight.grad(&grads).map(|g| g.abs().sum()),
            _ => None,
        };
        let grad: f32 = grad.expect("a gradient").into_scalar().elem();
        assert!(grad.is_finite() && grad > 0.0, "{config}: gradient {grad}");
        let comparator: f32 = model
            .comparator
            .weight_matrix
            .grad(&grads)
            .expect("a comparator gradient")
            .abs()
            .sum()
            .into_scalar()
            .elem();
        assert!(comparator > 0.0, "{config}");
    }
}

#[test]
fn fused_kernels_match_the_tensor_ops() {
    let _autodiff = crate::common::autodiff_lock();
    let device = Default::default();
    for config in grid() {
        // Weights of the test's own seed, not of whichever test seeded burn's generator last.
        CpuBackend::seed(&device, 3);
        let model = config.init::<CpuBackend>(&device);
        let g = batch(&config, 3, &device);
        let fused = model.encoder.forward_with(&g, Kernels::Fused);
        let tensor = model.encoder.forward_with(&g, Kernels::TensorOps);
        let scale: f32 = tensor.clone().abs().max().into_scalar().elem();
        let diff: f32 = (fused - tensor).abs().max().into_scalar().elem();
        assert!(
            diff <= 1e-4 * scale.max(1.0),
            "{config}: {diff} (scale {scale})"
        );
    }
}

#[test]
fn cached_comparisons_match_the_pairwise_formula() {
    let _autodiff = crate::common::autodiff_lock();
    let device = Default::default();
    for diff in [true, false] {
        let comparator = ComparatorConfig::new()
            .with_diff(diff)
            .init::<CpuBackend>(&device);
        let a = Tensor::<CpuBackend, 2>::random(
            [5, 32],
            burn::tensor::Distribution::Normal(0.0, 2.0),
            &device,
        );
        let b = Tensor::<CpuBackend, 2>::random(
            [7, 32],
            burn::tensor::Distribution::Normal(0.0, 2.0),
            &device,
        );
        let matrix = comparator.score_matrix(
            &comparator.prepare(a.clone()),
            &comparator.prepare(b.clone()),
        );
        for i in 0..5 {
            let rows = a.clone().narrow(0, i, 1).repeat_dim(0, 7);
            let direct = comparator.forward(rows, b.clone());
            let cached = matrix.clone().narrow(0, i, 1).reshape([7]);
            let err: f32 = (direct - cached).abs().max().into_scalar().elem();
            assert!(err < 1e-4, "diff {diff}: row {i} off by {err}");
        }
    }
}

#[test]
fn inference_gives_each_graph_the_same_bits_in_any_batch() {
    // Inference cuts a batch into pieces of graphs: a graph's vector must not depend on the
    // graphs beside it, nor on where the cuts fall.
    let _autodiff = crate::common::autodiff_lock();
    let device = Default::default();
    for config in grid() {
        let model = config.init::<CpuBackend>(&device);
        let inputs = inputs(&config, 9, 21);
        let encode = |batch: usize| {
            model
                .encoder
                .encode(&inputs, &config.encoder, batch, &device)
                .unwrap()
        };
        let whole = encode(inputs.len());
        assert_eq!(whole.len(), inputs.len());
        for batch in [1, 5] {
            assert_eq!(encode(batch), whole, "{config}: batches of {batch}");
        }
    }
}
