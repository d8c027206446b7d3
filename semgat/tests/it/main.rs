//! Integration tests of `semgat`, one module per topic.

mod cached;
mod checkpoints;
mod common;
mod gradients;
mod parity;
mod training;
mod variants;
mod vsg;
#[cfg(feature = "wgpu")]
mod wgpu;
