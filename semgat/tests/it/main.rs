//! Integration tests of `semgat`, one module per topic.

mod checkpoints;
mod common;
mod parity;
mod variants;
