//! Graph attention networks for semantic-graph loop closure, in burn.
//!
//! The paper's model (Yang et al., "LiDAR Loop Closure Detection using Semantic Graphs with
//! Graph Attention Networks"): three GAT branches (bbox, centroid, one-hot), self-attention
//! fusion, attention graph embedding and a comparison head with the DIFF term; the SGPR
//! baseline; the paper's ablations as configuration ([`EncoderConfig`], [`ComparatorConfig`]).
//! The encoder and the comparator are separate: a graph is encoded once into its graph vector,
//! and comparing cached vectors costs only the comparison head.
//!
//! # Example
//!
//! Graphs encoded once into vectors, then pairs scored from the vectors
//! (`examples/released_checkpoint.rs` loads the paper's released weights with
//! [`inference::load_checkpoint`]; `examples/tiny_training.rs` trains):
//!
//! ```
//! use semgat::{CpuBackend, ModelConfig, ModelKind};
//! use semgraph::{GraphConfig, ModelInput, build_graph};
//!
//! let device = Default::default();
//! let config = ModelConfig::of(ModelKind::Slc);
//! let model = config.init::<CpuBackend>(&device);
//! let inputs: Vec<ModelInput> = [1, 2]
//!     .map(|place| {
//!         let scan = semgraph::synthetic::suburban_scan(20_000, place);
//!         let graph = build_graph(&scan, &GraphConfig::default(), None);
//!         ModelInput::from_graph(&graph, &config.encoder.input_config(), 0)
//!     })
//!     .into();
//! let vectors = model.encoder.encode(&inputs, &config.encoder, 8, &device)?;
//! let score = model.comparator.compare(&vectors[..1], &vectors[1..], &device)?;
//! assert_eq!(vectors[0].len(), 32);
//! assert!((0.0..=1.0).contains(&score[0]));
//! # Ok::<(), semgat::Error>(())
//! ```

mod attention;
mod branch;
mod cached;
pub mod checkpoint;
mod comparator;
mod data;
mod device;
mod dropout;
mod edge_conv;
mod edge_order;
mod encoder;
mod encoder_plan;
mod error;
mod fused;
mod gat;
mod gather;
mod host;
pub mod inference;
mod kernels;
mod model;
mod model_check;
mod norm;
mod pooling;
pub mod simd;
pub mod training;
pub mod vsg;

pub use attention::{SelfAttention, SelfAttentionConfig};
pub use branch::{Branch, BranchConfig, Conv, GraphLayer, Kernels};
pub use cached::{HostComparator, HostQuery, HostVectors, MAX_SLICES};
pub use comparator::{Comparator, ComparatorConfig, PreparedVectors};
pub use data::{Geometry, GraphBatch};
pub use device::{AutodiffJob, BackendJob, Device};
pub use edge_conv::{EdgeConv, EdgeConvConfig};
pub use edge_order::EdgeOrder;
pub use encoder::{Encoder, EncoderConfig, Fusion, FusionConv};
pub use error::{Error, Result};
pub use fused::{FusedAutodiffBackend, FusedBackend};
pub use gat::{GatConv, GatConvConfig};
#[cfg(feature = "wgpu")]
pub use inference::GpuBackend;
pub use inference::{CpuBackend, PairScores, score_pairs, score_pairs_file};
pub use model::{Model, ModelConfig, ModelKind};
pub use model_check::{MAX_CLASSES, MAX_K, MAX_LAYERS, MAX_NODE_NUM, MAX_WIDTH};
pub use pooling::{Pooling, PoolingConfig, PoolingKind};
