//! The host kernels of the encoder, burn-free: a [`plan::Plan`], the flat parameter vector
//! and the batch on the host in; graph vectors, the tape of a training pass and the
//! parameters' gradients out ([`pass`]).
//!
//! burn's CPU backend pays a full pass over memory and an allocation per tensor op, and a
//! graph layer is about ten ops on `[rows, k, F']`. Here every layer runs per task of a few
//! graphs with the graphs' rows in cache: one matrix product projects the nodes, one loop
//! per node does the attention (or the edge maximum), batch norm, LeakyReLU and dropout, and
//! the backward pass mirrors it. The kernels are compiled for every SIMD tier
//! ([`crate::simd`]). [`crate::fused`] runs them under burn; the burn-op path
//! ([`crate::Kernels::TensorOps`]) computes the same function and is the reference the tests
//! compare against.

pub(crate) mod activation;
mod attention;
mod buffers;
mod conv;
mod edge;
pub(crate) mod gat;
pub(crate) mod gemm;
mod halves;
pub(crate) mod knn;
mod layers;
mod norm;
mod par;
pub(crate) mod pass;
pub(crate) mod plan;
mod pooling;
