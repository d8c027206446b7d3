//! g2o files: `VERTEX_SE3:QUAT id x y z qx qy qz qw` and
//! `EDGE_SE3:QUAT i j x y z qx qy qz qw` followed by the 21 upper-triangular entries of the
//! information matrix, row by row, plus `FIX 0` (the optimiser holds vertex 0 fixed).
//!
//! g2o's error of an SE3 edge is `[t; q.xyz]` of `Z⁻¹ Tᵢ⁻¹ Tⱼ`, the quaternion's vector part
//! being half the rotation vector for small errors; this crate's error uses the rotation
//! vector itself. The rotation blocks of the information matrix are scaled accordingly on
//! writing (×2 for the cross blocks, ×4 for the rotation block) and back on reading, so the
//! file means what g2o (and GTSAM's `readG2o`) read it to mean.

use crate::math::{Iso3, Mat6};
use crate::pose_graph::{EdgeKind, PoseEdge, PoseGraph};
use crate::{Error, Result};
use nalgebra::{Quaternion, Translation3, UnitQuaternion};
use std::collections::BTreeMap;
use std::fmt::Write;
use std::path::Path;

/// Scales between rotation-vector and quaternion-vector coordinates of an information matrix.
fn scale_rotation_blocks(info: &Mat6, factor: f64) -> Mat6 {
    Mat6::from_fn(|r, c| {
        let k = (if r >= 3 { factor } else { 1.0 }) * (if c >= 3 { factor } else { 1.0 });
        info[(r, c)] * k
    })
}

fn pose_fields(pose: &Iso3) -> [f64; 7] {
    let t = pose.translation.vector;
    let q = pose.rotation.quaternion();
    [t.x, t.y, t.z, q.i, q.j, q.k, q.w]
}

/// Formats a pose graph as g2o text. Loop edges are marked by a comment line before them
/// (`# loop`), which g2o ignores.
pub fn graph_to_g2o(graph: &PoseGraph) -> String {
    let mut out = String::new();
    let fields = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:.12e}"))
            .collect::<Vec<_>>()
            .join(" ")
    };
    for (i, pose) in graph.poses.iter().enumerate() {
        let _ = writeln!(out, "VERTEX_SE3:QUAT {i} {}", fields(&pose_fields(pose)));
    }
    for edge in &graph.edges {
        let info = scale_rotation_blocks(&edge.information, 2.0);
        let upper: Vec<f64> = (0..6)
            .flat_map(|r| (r..6).map(move |c| (r, c)))
            .map(|(r, c)| info[(r, c)])
            .collect();
        if edge.kind == EdgeKind::Loop {
            out.push_str("# loop\n");
        }
        let _ = writeln!(
            out,
            "EDGE_SE3:QUAT {} {} {} {}",
            edge.from,
            edge.to,
            fields(&pose_fields(&edge.measurement)),
            fields(&upper)
        );
    }
    if !graph.poses.is_empty() {
        out.push_str("FIX 0\n");
    }
    out
}

/// Writes a pose graph as a g2o file (atomically).
///
/// # Errors
/// [`Error::Data`] wrapping the I/O error, naming the file.
pub fn write_g2o(path: &Path, graph: &PoseGraph) -> Result<()> {
    Ok(semgraph::write_atomic(
        path,
        graph_to_g2o(graph).as_bytes(),
    )?)
}

/// Parses g2o text; `path` only names the source in errors. Vertices must be numbered
/// 0..n in any order; an edge after a `# loop` comment is a loop edge, others odometry.
///
/// # Errors
/// [`semgraph::Error::Parse`] with the line number for an unknown record, a wrong field count, a
/// non-finite number, a non-unit quaternion, a duplicate or missing vertex id, or an edge to
/// an unknown vertex.
pub fn graph_from_g2o(path: &Path, text: &str) -> Result<PoseGraph> {
    // By id, not in a Vec indexed by id: a file naming vertex 999999999 alone must not
    // allocate a billion slots (fuzzing note in FUZZING.md).
    let mut vertices: BTreeMap<usize, Iso3> = BTreeMap::new();
    let mut edges = Vec::new();
    let mut loop_next = false;
    for (i, raw) in text.lines().enumerate() {
        let line_no = i + 1;
        let line = raw.trim();
        if line.is_empty() {
            continue;
        }
        if line.starts_with('#') {
            loop_next = line.trim_start_matches('#').trim() == "loop";
            continue;
        }
        let mut fields = line.split_whitespace();
        let tag = fields.next().unwrap_or_default();
        let rest: Vec<&str> = fields.collect();
        let numbers = |expected: usize| -> Result<Vec<f64>> {
            if rest.len() != expected {
                return Err(Error::parse(
                    path,
                    line_no,
                    format!("{tag}: expected {expected} fields, found {}", rest.len()),
                ));
            }
            rest.iter()
                .map(|v| {
                    v.parse::<f64>()
                        .ok()
                        .filter(|x| x.is_finite())
                        .ok_or_else(|| {
                            Error::parse(path, line_no, format!("`{v}` is not a finite number"))
                        })
                })
                .collect()
        };
        let id = |v: f64| -> Result<usize> {
            (v >= 0.0 && v.fract() == 0.0 && v < 1e9)
                .then_some(v as usize)
                .ok_or_else(|| Error::parse(path, line_no, format!("`{v}` is not a vertex id")))
        };
        let pose = |v: &[f64]| -> Result<Iso3> {
            let q = Quaternion::new(v[6], v[3], v[4], v[5]);
            if (q.norm() - 1.0).abs() > 1e-3 {
                return Err(Error::parse(path, line_no, "quaternion is not unit length"));
            }
            Ok(Iso3::from_parts(
                Translation3::new(v[0], v[1], v[2]),
                UnitQuaternion::from_quaternion(q),
            ))
        };
        match tag {
            "VERTEX_SE3:QUAT" => {
                let v = numbers(8)?;
                let index = id(v[0])?;
                if vertices.insert(index, pose(&v[1..])?).is_some() {
                    return Err(Error::parse(
                        path,
                        line_no,
                        format!("vertex {index} defined twice"),
                    ));
                }
            }
            "EDGE_SE3:QUAT" => {
                let v = numbers(30)?;
                let (from, to) = (id(v[0])?, id(v[1])?);
                let mut info = Mat6::zeros();
                let mut k = 9;
                for r in 0..6 {
                    for c in r..6 {
                        info[(r, c)] = v[k];
                        info[(c, r)] = v[k];
                        k += 1;
                    }
                }
                edges.push((
                    line_no,
                    PoseEdge {
                        from,
                        to,
                        measurement: pose(&v[2..9])?,
                        information: scale_rotation_blocks(&info, 0.5),
                        kind: if loop_next {
                            EdgeKind::Loop
                        } else {
                            EdgeKind::Odometry
                        },
                    },
                ));
            }
            "FIX" => {
                // The optimiser holds vertex 0 fixed; another choice cannot be honoured.
                let fixed = id(numbers(1)?[0])?;
                if fixed != 0 {
                    return Err(Error::parse(
                        path,
                        line_no,
                        format!("FIX {fixed}: only vertex 0 can be fixed"),
                    ));
                }
            }
            other => {
                return Err(Error::parse(
                    path,
                    line_no,
                    format!("unknown record `{other}`"),
                ));
            }
        }
        loop_next = false;
    }
    // Ids in order: vertex i must be the i-th, else the first id without a vertex is named.
    if let Some(missing) = vertices
        .keys()
        .enumerate()
        .find_map(|(i, &id)| (id != i).then_some(i))
    {
        return Err(Error::parse(
            path,
            0,
            format!("vertex {missing} is missing"),
        ));
    }
    let poses: Vec<Iso3> = vertices.into_values().collect();
    let mut graph = PoseGraph {
        poses,
        edges: Vec::with_capacity(edges.len()),
    };
    for (line_no, edge) in edges {
        graph
            .add_edge(edge)
            .map_err(|e| Error::parse(path, line_no, e.to_string()))?;
    }
    Ok(graph)
}

/// Reads a g2o file.
///
/// # Errors
/// [`semgraph::Error::Io`] naming the file, or as [`graph_from_g2o`].
pub fn read_g2o(path: &Path) -> Result<PoseGraph> {
    let text =
        std::fs::read_to_string(path).map_err(|source| Error::io(path.to_path_buf(), source))?;
    graph_from_g2o(path, &text)
}
