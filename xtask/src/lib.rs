//! The paper's pipeline as a library: the stages that call several crates in order
//! ([`pipeline`]). `cargo xtask` (the binary of this package) parses flags and calls them;
//! the tests in `tests/` drive them directly. Nothing depends on this package.

pub mod pipeline;
