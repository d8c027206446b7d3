//! The one check of a model configuration, made before a model is built or anything is
//! written: every size at least 1 and within a bound, the widths that must divide, the
//! dropout rate, and the comparator fitting the encoder. A configuration that passes builds
//! and runs (the `model_config` fuzz target holds it to that).

use crate::branch::Conv;
use crate::encoder::Fusion;
use crate::model::ModelConfig;
use crate::pooling::PoolingKind;
use crate::{Error, Result};

/// The most nodes a graph may be laid out to: ten times SGPR's 100 (the paper varies 10 to
/// 90). The self-attentions over the nodes cost `node_num²` floats a head and graph, so at
/// this bound a batch of 64 graphs of 8 heads needs about 2 GiB.
pub const MAX_NODE_NUM: usize = 1000;

/// The widest layer (graph layers, graph vector, tensor network, bottleneck): 32 times the
/// paper's 32-d graph vector.
pub const MAX_WIDTH: usize = 1024;

/// The most graph layers a branch may have (the paper's has 3).
pub const MAX_LAYERS: usize = 16;

/// The most neighbours a node may have (the paper's k is 10).
pub const MAX_K: usize = 100;

/// The most node classes: a graph file's classes are bytes.
pub const MAX_CLASSES: usize = 256;

impl ModelConfig {
    /// Checks the configuration (see the module documentation).
    ///
    /// # Errors
    /// [`Error::ModelSetting`] naming the first setting out of range, by its path in the
    /// configuration's JSON (`encoder.node_num`).
    ///
    /// ```
    /// let mut config = semgat::ModelConfig::paper();
    /// assert!(config.check().is_ok());
    /// config.encoder.attention_heads = 7; // the fusion's 96 channels do not split in 7
    /// assert!(config.check().unwrap_err().to_string().contains("encoder.attention_heads"));
    /// ```
    pub fn check(&self) -> Result<()> {
        let e = &self.encoder;
        let c = &self.comparator;
        in_range("encoder.node_num", e.node_num, MAX_NODE_NUM)?;
        in_range("encoder.k", e.k, MAX_K)?;
        in_range("encoder.num_classes", e.num_classes, MAX_CLASSES)?;
        in_range("encoder.vector_size", e.vector_size, MAX_WIDTH)?;
        if e.hidden.len() > MAX_LAYERS {
            return bad(
                "encoder.hidden",
                format!("{} layers: at most {MAX_LAYERS}", e.hidden.len()),
            );
        }
        for (i, &width) in e.hidden.iter().enumerate() {
            in_range(&format!("encoder.hidden.{i}"), width, MAX_WIDTH)?;
        }
        if e.conv == Conv::Gat {
            in_range("encoder.head_channels", e.head_channels, MAX_WIDTH)?;
            let layers = e.hidden.iter().chain([&e.vector_size]);
            if let Some(width) = layers.copied().find(|w| w % e.head_channels != 0) {
                return bad(
                    "encoder.head_channels",
                    format!(
                        "{}: a GAT layer of {width} outputs does not split into heads of {} \
                         channels",
                        e.head_channels, e.head_channels
                    ),
                );
            }
        }
        let branches = 2 + usize::from(e.geometry.is_some());
        let attended = [
            (
                e.fusion == Fusion::SelfAttention,
                branches * e.vector_size,
                "fusion",
            ),
            (
                e.pooling == PoolingKind::SelfAttention,
                e.vector_size,
                "pooling",
            ),
        ];
        for (width, part) in attended.iter().filter(|a| a.0).map(|a| (a.1, a.2)) {
            in_range("encoder.attention_heads", e.attention_heads, width)?;
            if width % e.attention_heads != 0 {
                return bad(
                    "encoder.attention_heads",
                    format!(
                        "{}: the {part} self-attention's {width} channels do not split into \
                         that many heads",
                        e.attention_heads
                    ),
                );
            }
        }
        if !(0.0..1.0).contains(&e.dropout) {
            return bad(
                "encoder.dropout",
                format!("{}: must be in [0, 1)", e.dropout),
            );
        }
        if c.vector_size != e.vector_size {
            return bad(
                "comparator.vector_size",
                format!(
                    "{}: the comparator compares the encoder's {}-d graph vectors",
                    c.vector_size, e.vector_size
                ),
            );
        }
        in_range("comparator.tensor_neurons", c.tensor_neurons, MAX_WIDTH)?;
        in_range("comparator.bottleneck", c.bottleneck, MAX_WIDTH)
    }
}

/// `Err` of [`Error::ModelSetting`].
fn bad(setting: &str, reason: String) -> Result<()> {
    Err(Error::ModelSetting {
        setting: setting.into(),
        reason,
    })
}

/// Checks `1 <= value <= max`.
fn in_range(setting: &str, value: usize, max: usize) -> Result<()> {
    if (1..=max).contains(&value) {
        Ok(())
    } else {
        bad(setting, format!("{value}: must be 1 to {max}"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_published_models_and_the_ablations_pass() {
        assert!(ModelConfig::paper().check().is_ok());
        assert!(ModelConfig::sgpr().check().is_ok());
        let mut fpfh = ModelConfig::paper();
        fpfh.encoder.geometry = Some(crate::Geometry::Fpfh);
        assert!(fpfh.check().is_ok());
    }

    #[test]
    fn each_impossible_size_names_its_setting() {
        type Edit = fn(&mut ModelConfig);
        let cases: [(Edit, &str); 16] = [
            (|m| m.encoder.node_num = 0, "encoder.node_num"),
            (|m| m.encoder.node_num = 100_000_000, "encoder.node_num"),
            (|m| m.encoder.vector_size = 0, "encoder.vector_size"),
            (|m| m.encoder.head_channels = 0, "encoder.head_channels"),
            (|m| m.encoder.head_channels = 3, "encoder.head_channels"),
            (|m| m.encoder.num_classes = 0, "encoder.num_classes"),
            (|m| m.encoder.attention_heads = 0, "encoder.attention_heads"),
            (|m| m.encoder.attention_heads = 7, "encoder.attention_heads"),
            (|m| m.encoder.dropout = 2.0, "encoder.dropout"),
            (|m| m.encoder.dropout = f64::NAN, "encoder.dropout"),
            (|m| m.encoder.k = 0, "encoder.k"),
            (|m| m.encoder.hidden = vec![64, 0], "encoder.hidden.1"),
            (
                |m| m.comparator.tensor_neurons = 0,
                "comparator.tensor_neurons",
            ),
            (|m| m.comparator.bottleneck = 0, "comparator.bottleneck"),
            (|m| m.comparator.vector_size = 16, "comparator.vector_size"),
            (|m| m.encoder.hidden = vec![8; 17], "encoder.hidden"),
        ];
        for (edit, setting) in cases {
            let mut config = ModelConfig::paper();
            edit(&mut config);
            let err = config.check().unwrap_err().to_string();
            assert!(err.contains(&format!("`{setting}`")), "{setting}: {err}");
        }
    }

    #[test]
    fn the_head_checks_apply_only_where_the_heads_are() {
        // SGPR: EdgeConv (no GAT heads), conv fusion and SimGNN pooling (no attention heads).
        let mut sgpr = ModelConfig::sgpr();
        sgpr.encoder.head_channels = 3;
        sgpr.encoder.attention_heads = 7;
        assert!(sgpr.check().is_ok());
        // The paper's pooling attends over the 32-d vectors: 96 / 3 heads fits the fusion,
        // but 32 / 3 does not.
        let mut paper = ModelConfig::paper();
        paper.encoder.attention_heads = 3;
        let err = paper.check().unwrap_err().to_string();
        assert!(
            err.contains("pooling self-attention's 32 channels"),
            "{err}"
        );
    }
}
