//! Which points registration keeps, the label it matches them by and the weight of their
//! residuals: the paper's semantic settings, or none of them (the F-LOAM-like variant).

use crate::{Error, Result};
use semgraph::ClassMap;
use serde::{Deserialize, Serialize};

/// The paper's semantic registration settings (`semantic_registration` in the paper's tables).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SemanticConfig {
    /// Raw or learning class names whose points are dropped (moving classes are always
    /// dropped).
    pub removed: Vec<String>,
    /// Learning classes whose residuals get `heavy_weight`.
    pub heavy: Vec<String>,
    /// Weight of the residuals of the `heavy` classes.
    pub heavy_weight: f64,
    /// Weight of every other class.
    pub light_weight: f64,
}

impl Default for SemanticConfig {
    /// Cars, trucks, buses, other vehicles, people, cyclists and outliers removed; traffic
    /// signs, poles and buildings weighted 1.2, the rest 0.8.
    fn default() -> Self {
        let names = |list: &[&str]| list.iter().map(|s| s.to_string()).collect();
        SemanticConfig {
            removed: names(&[
                "car",
                "truck",
                "bus",
                "other-vehicle",
                "person",
                "bicyclist",
                "motorcyclist",
                "outlier",
            ]),
            heavy: names(&["traffic-sign", "pole", "building"]),
            heavy_weight: 1.2,
            light_weight: 0.8,
        }
    }
}

/// Marks a dropped raw id.
const DROPPED: u8 = u8::MAX;

/// Per raw label id: dropped or kept, and if kept its matching label; per label its weight.
///
/// ```
/// use semreg::{ClassPolicy, SemanticConfig};
/// let map = semgraph::ClassMap::semantic_kitti();
/// let policy = ClassPolicy::semantic(&map, &SemanticConfig::default()).unwrap();
/// assert_eq!(policy.label(10), None); // car
/// assert_eq!(policy.label(252), None); // moving-car
/// let building = policy.label(50).unwrap();
/// assert_eq!(policy.weight(building), 1.2);
/// assert_eq!(policy.weight(policy.label(70).unwrap()), 0.8); // vegetation
/// let plain = ClassPolicy::geometric();
/// assert_eq!((plain.label(10), plain.weight(0)), (Some(0), 1.0));
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct ClassPolicy {
    label_of_raw: Vec<u8>,
    weight_of_label: Vec<f64>,
}

impl ClassPolicy {
    /// The semantic policy: moving classes and `config.removed` dropped, one label per
    /// learning class of `map`, class weights from `config`.
    ///
    /// # Errors
    /// [`Error::Invalid`] when a name of `config` is neither a raw nor a learning class of
    /// `map`, or a weight is not positive.
    pub fn semantic(map: &ClassMap, config: &SemanticConfig) -> Result<ClassPolicy> {
        let learning = map.learning_classes();
        for name in config.removed.iter().chain(&config.heavy) {
            let known = learning.iter().any(|l| l == name)
                || map.raw_classes().iter().any(|r| &r.name == name);
            if !known {
                return Err(Error::invalid(
                    "semantic config",
                    format!("`{name}` is not a class of map {}", map.name()),
                ));
            }
        }
        if !(config.heavy_weight > 0.0 && config.light_weight > 0.0) {
            return Err(Error::invalid(
                "semantic config",
                "weights must be positive",
            ));
        }
        let removed = |name: &str| config.removed.iter().any(|r| r == name);
        let mut label_of_raw: Vec<u8> = (0..=u16::MAX).map(|raw| map.learning_class(raw)).collect();
        for raw in map.raw_classes() {
            let learning_name = &learning[usize::from(raw.learning)];
            if raw.dynamic || removed(&raw.name) || removed(learning_name) {
                label_of_raw[usize::from(raw.id)] = DROPPED;
            }
        }
        let weight_of_label = learning
            .iter()
            .map(|name| {
                if config.heavy.contains(name) {
                    config.heavy_weight
                } else {
                    config.light_weight
                }
            })
            .collect();
        Ok(ClassPolicy {
            label_of_raw,
            weight_of_label,
        })
    }

    /// The geometric policy (F-LOAM-like): every point kept, one label, weight 1.
    pub fn geometric() -> ClassPolicy {
        ClassPolicy {
            label_of_raw: vec![0; usize::from(u16::MAX) + 1],
            weight_of_label: vec![1.0],
        }
    }

    /// The matching label of a raw semantic id, or `None` when such points are dropped.
    pub fn label(&self, raw: u16) -> Option<u8> {
        let label = self.label_of_raw[usize::from(raw)];
        (label != DROPPED).then_some(label)
    }

    /// The residual weight of a label (1 for labels the policy does not know).
    pub fn weight(&self, label: u8) -> f64 {
        self.weight_of_label
            .get(usize::from(label))
            .copied()
            .unwrap_or(1.0)
    }

    /// Number of labels (one kd-tree each).
    pub fn label_count(&self) -> usize {
        self.weight_of_label.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_classes_are_dropped_and_weighted() {
        let map = ClassMap::semantic_kitti();
        let policy = ClassPolicy::semantic(&map, &SemanticConfig::default()).unwrap();
        // car, bus, truck, other-vehicle, person, bicyclist, motorcyclist, outlier, moving-*
        for raw in [
            10, 13, 18, 20, 30, 31, 32, 1, 252, 253, 254, 255, 256, 257, 258, 259,
        ] {
            assert_eq!(policy.label(raw), None, "raw {raw}");
        }
        // road, building, vegetation, pole, traffic-sign, bicycle (parked) are kept
        for raw in [40, 50, 70, 80, 81, 11] {
            assert!(policy.label(raw).is_some(), "raw {raw}");
        }
        let weight = |raw| policy.weight(policy.label(raw).unwrap());
        assert_eq!([weight(81), weight(80), weight(50)], [1.2; 3]);
        assert_eq!([weight(40), weight(70), weight(71)], [0.8; 3]);
        assert_eq!(policy.label_count(), 20);
    }

    #[test]
    fn unknown_class_names_are_rejected() {
        let config = SemanticConfig {
            removed: vec!["spaceship".into()],
            ..SemanticConfig::default()
        };
        let err = ClassPolicy::semantic(&ClassMap::semantic_kitti(), &config).unwrap_err();
        assert!(err.to_string().contains("spaceship"), "{err}");
    }
}
