//! semeval's integration tests, one binary.

mod protocols;
