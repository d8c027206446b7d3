//! Integration tests of `semgat`, one module per topic.

mod common;
mod parity;
