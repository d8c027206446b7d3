//! The crate's error type.

/// Everything that can go wrong in an evaluation run.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Reading or building graphs, poses or pairs.
    #[error(transparent)]
    Graph(#[from] semgraph::Error),
    /// Simulating a sequence.
    #[error(transparent)]
    Simulation(#[from] semsim::Error),
    /// Running or training a network.
    #[error(transparent)]
    Network(#[from] semgat::Error),
    /// A pair needs a frame that has no graph.
    #[error("pair ({i}, {j}): no graph for frame {missing}")]
    MissingGraph {
        /// First frame of the pair.
        i: usize,
        /// Second frame of the pair.
        j: usize,
        /// The frame without a graph.
        missing: usize,
    },
}

/// The crate's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
