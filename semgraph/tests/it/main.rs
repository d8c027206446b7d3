//! Integration tests of `semgraph`, one binary with a module per topic.

mod bad_input;
mod graph_acceptance;
mod kitti360;
mod shared_data;
