//! Seeded random inputs shared by the benches.

pub use semgraph::synthetic::random_inputs;
