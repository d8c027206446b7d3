//! Training tests, in a process of their own: they compare runs bit for bit, and burn's
//! backend generator (weight initialisation) is process-wide, so tests that initialise models
//! outside `train` must not run beside them.

mod bad_input;
mod common;
mod learning;
mod places;
mod recipe;
mod resume;
