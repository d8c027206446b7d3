//! Cross-crate integration tests, one binary with a module per topic.

mod scan_context_simulated;
