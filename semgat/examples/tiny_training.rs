//! A tiny training run of the paper's architecture (made small) on synthetic places: a place
//! is a seeded layout of objects, a scan of it sees each object with probability 0.8, moved
//! by up to 0.3 m; revisits are two scans of one place, non-revisits scans of two. Prints the
//! held-out places' mean scores before and after training.
//!
//! `cargo run -p semgat --example tiny_training`

use burn::backend::Autodiff;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use semgat::training::{GraphPair, GraphPairs, Progress, Run, TrainingConfig, train};
use semgat::{ComparatorConfig, CpuBackend, EncoderConfig, Model, ModelConfig, score_pairs};
use semgraph::{ModelInput, Node, SemanticGraph};

type Train = Autodiff<CpuBackend>;

/// A place: 20 objects, their classes leaning to three of the 12.
fn place(rng: &mut ChaCha8Rng) -> Vec<(u8, [f32; 3])> {
    let own: [u8; 3] = std::array::from_fn(|_| rng.random_range(0..12));
    (0..20)
        .map(|_| {
            let class = if rng.random_bool(0.7) {
                own[rng.random_range(0..3)]
            } else {
                rng.random_range(0..12)
            };
            (
                class,
                std::array::from_fn(|_| rng.random_range(-25.0..25.0)),
            )
        })
        .collect()
}

/// One scan of `place`: each object seen with probability 0.8, moved by up to 0.3 m.
fn scan(place: &[(u8, [f32; 3])], rng: &mut ChaCha8Rng) -> SemanticGraph {
    let mut nodes = Vec::new();
    for &(class, centre) in place {
        if rng.random_bool(0.8) {
            let moved = centre.map(|c| c + rng.random_range(-0.3..0.3));
            nodes.push(Node::centred_box(class, moved, [1.0, 1.0, 1.0], 100));
        }
    }
    SemanticGraph {
        nodes,
        ..Default::default()
    }
}

/// `count` pairs over `places`, revisits and non-revisits alternating.
fn pairs(places: &[Vec<(u8, [f32; 3])>], count: usize, rng: &mut ChaCha8Rng) -> GraphPairs {
    let mut set = GraphPairs::new();
    for k in 0..count {
        let (a, positive) = (rng.random_range(0..places.len()), k % 2 == 0);
        let b = if positive {
            a
        } else {
            (a + rng.random_range(1..places.len())) % places.len()
        };
        let first = set.push_graph(scan(&places[a], rng));
        let second = set.push_graph(scan(&places[b], rng));
        set.push_pair(GraphPair {
            first,
            second,
            positive,
        })
        .expect("both graphs were pushed");
    }
    set
}

/// The mean score of the revisits and of the non-revisits among `pairs`.
fn mean_scores<B: semgat::FusedBackend>(
    model: &Model<B>,
    config: &ModelConfig,
    pairs: &[(ModelInput, ModelInput)],
    labels: &[bool],
) -> Result<(f32, f32), semgat::Error> {
    let scores = score_pairs(model, config, pairs, 32, &Default::default())?.scores;
    let mean = |revisit: bool| {
        let of: Vec<f32> = (scores.iter().zip(labels))
            .filter(|(_, l)| **l == revisit)
            .map(|(s, _)| *s)
            .collect();
        of.iter().sum::<f32>() / of.len().max(1) as f32
    };
    Ok((mean(true), mean(false)))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let config = ModelConfig::new(
        EncoderConfig::paper()
            .with_node_num(20)
            .with_k(5)
            .with_hidden(vec![16])
            .with_vector_size(16),
        ComparatorConfig::paper().with_vector_size(16),
    );
    let training = TrainingConfig::new()
        .with_epochs(8)
        .with_batch_size(32)
        .with_learning_rate(3e-3)
        .with_seed(1);
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let training_places: Vec<_> = (0..40).map(|_| place(&mut rng)).collect();
    let held_out_places: Vec<_> = (0..20).map(|_| place(&mut rng)).collect();
    let training_pairs = pairs(&training_places, 320, &mut rng);
    // Held-out pairs as model inputs, with their labels.
    let input = config.encoder.input_config();
    let (held_out, labels): (Vec<_>, Vec<bool>) = (0..100)
        .map(|k| {
            let a = k % held_out_places.len();
            let b = if k % 2 == 0 {
                a
            } else {
                (a + 1 + k / 2) % held_out_places.len()
            };
            let graph = |p: usize, rng: &mut ChaCha8Rng| {
                ModelInput::from_graph(&scan(&held_out_places[p], rng), &input, 0)
            };
            ((graph(a, &mut rng), graph(b, &mut rng)), a == b)
        })
        .unzip();

    let device = Default::default();
    // burn's initialisers draw from the backend's generator: seeded, as every random step.
    <Train as burn::prelude::Backend>::seed(&device, 0);
    let untrained: Model<Train> = config.init(&device);
    let (r, n) = mean_scores(&untrained, &config, &held_out, &labels)?;
    println!("before training: held-out revisits {r:.3}, non-revisits {n:.3}");
    let run = Run::new(&config, &training, &training_pairs);
    let trained = train::<Train>(&run, &device, &mut |progress| {
        if let Progress::Epoch { report, .. } = progress {
            println!("epoch {}: loss {:.4}", report.epoch, report.mean_loss);
        }
    })?;
    let (r, n) = mean_scores(&trained.model, &config, &held_out, &labels)?;
    println!("after training:  held-out revisits {r:.3}, non-revisits {n:.3}");
    Ok(())
}
