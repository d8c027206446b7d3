//! The command line and the pipeline library, one test binary with a module per topic.

mod cli;
mod common;
mod evaluate;
mod reproduce_quick;
mod train;
