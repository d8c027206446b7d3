//! semreg's integration tests, one module per topic, on the synthetic street of
//! `benches/common.rs`.

#[path = "../../benches/common.rs"]
mod common;

mod deskew;
mod g2o;
mod odometry;
mod pose_graph;
mod registration;
