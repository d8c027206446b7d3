//! How much work a reproduction run does. This is the one place where the quick run differs
//! from the full one: the code path is the same, only these sizes change.

use semgat::training::TrainingConfig;

/// The sizes of a run: frames simulated, the training schedule, the node-count sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct Budget {
    /// Simulate (and evaluate) every `stride`-th frame of a trajectory (a real dataset is
    /// read at every frame its pair lists name).
    pub stride: usize,
    /// Training settings of every model of the tables (the seed is the run's).
    pub training: TrainingConfig,
    /// Training pairs kept from each training sequence at most, drawn with the run's seed
    /// (`None`: all).
    pub pairs_per_sequence: Option<usize>,
    /// Node counts of the node-count table (empty: no such table's models).
    pub node_counts: Vec<usize>,
    /// Whether the module-ablation and geometry-feature models are trained (and the FPFH
    /// graphs built); without, those tables are left empty.
    pub sweeps: bool,
}

impl Budget {
    /// The paper's schedule (50 epochs of batch 128 at learning rate 1e-4, every pair) and
    /// node counts 10, 20, ..., 90. Generated and `--kitti` runs simulate every 5th frame:
    /// a stride-1 sequence is about 5 GB of scans, which the disk of a laptop does not hold
    /// six times over.
    pub fn full() -> Budget {
        Budget {
            stride: 5,
            training: TrainingConfig::new(),
            pairs_per_sequence: None,
            node_counts: (1..=9).map(|k| 10 * k).collect(),
            sweeps: true,
        }
    }

    /// The quick run (`--quick`): every 10th frame, a short schedule at learning rate 1e-3,
    /// a few hundred pairs per training sequence, node counts 10, 30, 50, 70, 90.
    pub fn quick() -> Budget {
        Budget {
            stride: 10,
            training: TrainingConfig::new()
                .with_epochs(6)
                .with_batch_size(32)
                .with_learning_rate(1e-3),
            pairs_per_sequence: Some(600),
            node_counts: vec![10, 30, 50, 70, 90],
            sweeps: true,
        }
    }
}
