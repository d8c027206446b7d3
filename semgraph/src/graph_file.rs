//! Graph files: SG_PR's JSON (`nodes`, `centers`, `edges`, `weights`, `pose`), extended with
//! `bboxes` (`[x_lo, x_hi, y_lo, y_hi, z_lo, z_hi]` per node), `point_counts` and optional
//! `descriptors`. Files without the extensions (such as SG_PR's own) load unchanged.

use crate::graph::{Edge, Node, SemanticGraph};
use crate::io::{read_text, write_atomic};
use crate::math::Point3;
use crate::poses::{pose_from_row, pose_to_row};
use crate::{Error, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The JSON shape of a graph file, field for field.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct GraphFile {
    /// Node class per node.
    pub nodes: Vec<i64>,
    /// Node centroid per node.
    pub centers: Vec<[f64; 3]>,
    /// Node box per node (extension).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bboxes: Option<Vec<[f64; 6]>>,
    /// Node point count per node (extension).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub point_counts: Option<Vec<usize>>,
    /// Node descriptor per node (extension, FPFH ablation).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub descriptors: Option<Vec<Vec<f32>>>,
    /// Edges as node index pairs.
    #[serde(default)]
    pub edges: Vec<[i64; 2]>,
    /// Edge weights, one per edge.
    #[serde(default)]
    pub weights: Vec<f64>,
    /// The KITTI pose row of the scan (12 numbers), when known.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pose: Option<Vec<f64>>,
}

impl GraphFile {
    /// Converts to a graph, checking that the arrays fit together; `path` names the source.
    ///
    /// A file without `bboxes` gives each node an empty box at its centroid.
    ///
    /// # Errors
    /// [`Error::Json`] naming `path` on mismatched lengths, negative or too large classes,
    /// out-of-range edges, a value that is not a finite `f32` (what the networks read), an
    /// inverted box (`lo > hi`), or a pose that is not 12 finite numbers of a rotation and a
    /// translation.
    pub fn into_graph(self, path: &Path) -> Result<SemanticGraph> {
        let n = self.nodes.len();
        let check_len = |what: &str, len: usize| {
            if len == n {
                Ok(())
            } else {
                Err(Error::json(path, format!("{len} {what} for {n} nodes")))
            }
        };
        check_len("centers", self.centers.len())?;
        if let Some(b) = &self.bboxes {
            check_len("bboxes", b.len())?;
        }
        if let Some(c) = &self.point_counts {
            check_len("point_counts", c.len())?;
        }
        if let Some(d) = &self.descriptors {
            check_len("descriptors", d.len())?;
        }
        if self.weights.len() != self.edges.len() {
            return Err(Error::json(
                path,
                format!(
                    "{} weights for {} edges",
                    self.weights.len(),
                    self.edges.len()
                ),
            ));
        }
        // The networks read f32: a value is checked after the cast (1e39 is a finite f64).
        let finite = |v: &[f32]| v.iter().all(|x| x.is_finite());
        let mut nodes = Vec::with_capacity(n);
        for i in 0..n {
            let class = u8::try_from(self.nodes[i])
                .map_err(|_| Error::json(path, format!("node {i} has class {}", self.nodes[i])))?;
            let c = self.centers[i].map(|v| v as f32);
            let b = self
                .bboxes
                .as_ref()
                .map_or([c[0], c[0], c[1], c[1], c[2], c[2]], |b| {
                    b[i].map(|v| v as f32)
                });
            let descriptor = self.descriptors.as_ref().map(|d| d[i].clone());
            if !finite(&c) || !finite(&b) || !descriptor.as_deref().is_none_or(finite) {
                return Err(Error::json(
                    path,
                    format!(
                        "node {i} has a value that is not a finite 32-bit float (NaN, \
                         infinite, or beyond ±3.4e38)"
                    ),
                ));
            }
            if let Some(axis) = (0..3).find(|&k| b[2 * k] > b[2 * k + 1]) {
                let name = ["x", "y", "z"][axis];
                return Err(Error::json(
                    path,
                    format!(
                        "node {i} has an inverted box: {name}_lo {} > {name}_hi {}",
                        b[2 * axis],
                        b[2 * axis + 1]
                    ),
                ));
            }
            nodes.push(Node {
                class,
                centroid: Point3::new(c[0], c[1], c[2]),
                bbox: Node::bbox_from_channels(b),
                point_count: self.point_counts.as_ref().map_or(0, |c| c[i]),
                descriptor,
            });
        }
        let edges = self
            .edges
            .iter()
            .zip(&self.weights)
            .enumerate()
            .map(|(k, (&[a, b], &w))| {
                let in_range =
                    |x: i64| usize::try_from(x).ok().filter(|&x| x < n).map(|x| x as u32);
                let weight = w as f32;
                if !weight.is_finite() {
                    return Err(Error::json(
                        path,
                        format!("edge {k} has a weight that is not a finite 32-bit float"),
                    ));
                }
                match (in_range(a), in_range(b)) {
                    (Some(a), Some(b)) => Ok(Edge {
                        from: a.min(b),
                        to: a.max(b),
                        weight,
                    }),
                    _ => Err(Error::json(
                        path,
                        format!("edge [{a}, {b}] outside {n} nodes"),
                    )),
                }
            })
            .collect::<Result<Vec<_>>>()?;
        let pose = match self.pose {
            None => None,
            Some(p) => {
                let row: [f64; 12] = p
                    .as_slice()
                    .try_into()
                    .ok()
                    .filter(|r: &[f64; 12]| r.iter().all(|v| v.is_finite()))
                    .ok_or_else(|| {
                        Error::json(
                            path,
                            format!("pose has {} values, expected 12 finite", p.len()),
                        )
                    })?;
                Some(
                    pose_from_row(&row)
                        .map_err(|reason| Error::json(path, format!("pose: {reason}")))?,
                )
            }
        };
        Ok(SemanticGraph { nodes, edges, pose })
    }

    /// The file form of a graph, with all extensions.
    pub fn from_graph(graph: &SemanticGraph) -> GraphFile {
        let nodes = &graph.nodes;
        let all_descriptors = !nodes.is_empty() && nodes.iter().all(|n| n.descriptor.is_some());
        GraphFile {
            nodes: nodes.iter().map(|n| i64::from(n.class)).collect(),
            centers: nodes
                .iter()
                .map(|n| [0, 1, 2].map(|k| f64::from(n.centroid[k])))
                .collect(),
            bboxes: Some(
                nodes
                    .iter()
                    .map(|n| n.bbox_channels().map(f64::from))
                    .collect(),
            ),
            point_counts: Some(nodes.iter().map(|n| n.point_count).collect()),
            descriptors: all_descriptors
                .then(|| nodes.iter().filter_map(|n| n.descriptor.clone()).collect()),
            edges: graph
                .edges
                .iter()
                .map(|e| [i64::from(e.from), i64::from(e.to)])
                .collect(),
            weights: graph.edges.iter().map(|e| f64::from(e.weight)).collect(),
            pose: graph.pose.map(|p| pose_to_row(&p).to_vec()),
        }
    }
}

/// Parses a graph from JSON text; `path` only names the source in errors.
///
/// # Errors
/// [`Error::Json`] naming `path` when the text is malformed or inconsistent.
pub fn graph_from_json_str(path: &Path, text: &str) -> Result<SemanticGraph> {
    let file: GraphFile = serde_json::from_str(text).map_err(|e| Error::json(path, e))?;
    file.into_graph(path)
}

/// The JSON text of a graph file.
///
/// # Errors
/// The serialiser's error (none is known for plain numbers and strings).
pub fn graph_to_json(graph: &SemanticGraph) -> serde_json::Result<String> {
    serde_json::to_string(&GraphFile::from_graph(graph))
}

/// Reads a graph file.
///
/// # Errors
/// [`Error::Io`] or [`Error::Json`], naming the file.
pub fn read_graph(path: &Path) -> Result<SemanticGraph> {
    graph_from_json_str(path, &read_text(path)?)
}

/// Writes a graph file (atomically).
///
/// # Errors
/// [`Error::Io`] naming the file; [`Error::Invalid`] naming it when a value is not finite
/// (JSON would write it as `null`, and the file would not read back).
pub fn write_graph(path: &Path, graph: &SemanticGraph) -> Result<()> {
    if let Some(what) = first_non_finite(graph) {
        return Err(Error::invalid(
            path.display().to_string(),
            format!("{what} holds a value that is not finite"),
        ));
    }
    let text = graph_to_json(graph).map_err(|e| Error::json(path, e))?;
    write_atomic(path, text.as_bytes())
}

/// The first part of `graph` with a value that is not finite, named.
fn first_non_finite(graph: &SemanticGraph) -> Option<String> {
    let node = graph.nodes.iter().position(|n| {
        !(n.centroid.iter().all(|v| v.is_finite())
            && n.bbox_channels().iter().all(|v| v.is_finite())
            && n.descriptor.iter().flatten().all(|v| v.is_finite()))
    });
    if let Some(i) = node {
        return Some(format!("node {i}"));
    }
    if let Some(k) = graph.edges.iter().position(|e| !e.weight.is_finite()) {
        return Some(format!("edge {k}"));
    }
    graph
        .pose
        .filter(|p| !pose_to_row(p).iter().all(|v| v.is_finite()))
        .map(|_| "the pose".to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_graph_with_a_nan_is_refused_before_anything_is_written() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("000000.json");
        let mut graph = SemanticGraph {
            nodes: vec![Node::centred_box(0, [1.0, 2.0, 3.0], [0.5; 3], 10); 2],
            ..SemanticGraph::default()
        };
        write_graph(&path, &graph).unwrap();
        std::fs::remove_file(&path).unwrap();
        graph.nodes[1].centroid.y = f32::NAN;
        let message = write_graph(&path, &graph).unwrap_err().to_string();
        assert!(
            message.contains("node 1") && message.contains("000000.json"),
            "{message}"
        );
        assert!(!path.exists());
    }

    #[test]
    fn sg_pr_json_without_extensions_loads() {
        let text = r#"{"nodes": [0, 5], "centers": [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]],
            "edges": [[0, 1]], "weights": [0.5], "pose": [1,0,0,0, 0,1,0,0, 0,0,1,0]}"#;
        let g = graph_from_json_str(Path::new("g.json"), text).unwrap();
        assert_eq!(g.nodes.len(), 2);
        assert_eq!(g.nodes[1].class, 5);
        assert_eq!(
            g.edges,
            vec![Edge {
                from: 0,
                to: 1,
                weight: 0.5
            }]
        );
        assert_eq!(g.nodes[0].bbox_channels(), [1.0, 1.0, 2.0, 2.0, 3.0, 3.0]);
    }

    #[test]
    fn graphs_round_trip() {
        let text = r#"{"nodes": [3], "centers": [[1.5, 2.0, 3.0]], "bboxes": [[1, 2, 1.5, 2.5, 2.75, 3.25]],
            "point_counts": [40], "edges": [], "weights": []}"#;
        let g = graph_from_json_str(Path::new("g.json"), text).unwrap();
        let back = graph_from_json_str(Path::new("g2.json"), &graph_to_json(&g).unwrap()).unwrap();
        assert_eq!(back, g);
    }

    #[test]
    fn malformed_files_name_the_file_and_problem() {
        for (text, needle) in [
            ("{\"nodes\": [0], ", "EOF"),
            (
                r#"{"nodes": [0, 1], "centers": [[0,0,0]]}"#,
                "1 centers for 2 nodes",
            ),
            (r#"{"nodes": [-1], "centers": [[0,0,0]]}"#, "class -1"),
            (
                r#"{"nodes": [0], "centers": [[0,0,0]], "edges": [[0, 4]], "weights": [1]}"#,
                "outside",
            ),
            (
                r#"{"nodes": [], "centers": [], "pose": [1, 2]}"#,
                "pose has 2 values",
            ),
            (
                r#"{"nodes": [0, 1], "centers": [[0,0,0], [1e39,0,0]]}"#,
                "node 1 has a value that is not a finite 32-bit float",
            ),
            (
                r#"{"nodes": [0], "centers": [[0,0,0]], "descriptors": [[1e39]]}"#,
                "node 0 has a value that is not a finite 32-bit float",
            ),
            (
                r#"{"nodes": [0, 0], "centers": [[0,0,0], [0,0,0]], "edges": [[0, 1]], "weights": [-1e40]}"#,
                "edge 0 has a weight that is not a finite 32-bit float",
            ),
            (
                r#"{"nodes": [0], "centers": [[0,0,0]], "bboxes": [[0, 1, 2, 1, 0, 1]]}"#,
                "node 0 has an inverted box: y_lo 2 > y_hi 1",
            ),
            (
                r#"{"nodes": [], "centers": [], "pose": [0,0,0,1, 0,0,0,2, 0,0,0,3]}"#,
                "pose: the rotation block is not a rotation",
            ),
        ] {
            let err = graph_from_json_str(Path::new("bad/000001.json"), text)
                .unwrap_err()
                .to_string();
            assert!(
                err.contains("bad/000001.json") && err.contains(needle),
                "{err}"
            );
        }
    }
}
