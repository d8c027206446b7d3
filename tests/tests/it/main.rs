//! Cross-crate integration tests, one binary with a module per topic.

mod reproduce_quick;
