//! Training (todo).
