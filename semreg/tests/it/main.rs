//! semreg's integration tests, one module per topic, on the synthetic street of `common.rs`
//! (and, for deskewing, the simulator's sweeps).

mod common;

mod deskew;
mod fast_start;
mod g2o;
mod odometry;
mod pose_graph;
mod registration;
mod slam;
