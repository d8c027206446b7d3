//! g2o files round-trip, and malformed ones fail with the file and line named.

use semreg::g2o::{graph_from_g2o, graph_to_g2o, read_g2o, write_g2o};
use semreg::math::Iso3;
use semreg::{EdgeKind, PoseEdge, PoseGraph, information};
use std::path::Path;

fn graph() -> PoseGraph {
    let poses: Vec<Iso3> = (0..5)
        .map(|i| {
            let s = i as f64;
            Iso3::new(
                nalgebra::Vector3::new(s, 0.3 * s, -0.1 * s),
                nalgebra::Vector3::new(0.01 * s, -0.02, 0.3 * s),
            )
        })
        .collect();
    let mut info = information(0.1, 0.05);
    info[(0, 4)] = 3.0;
    info[(4, 0)] = 3.0;
    let mut graph = PoseGraph::from_odometry(&poses, info);
    graph
        .add_edge(PoseEdge {
            from: 0,
            to: 4,
            measurement: poses[0].inverse() * poses[4] * Iso3::translation(0.01, 0.0, 0.0),
            information: information(0.2, 0.02),
            kind: EdgeKind::Loop,
        })
        .unwrap();
    graph
}

#[test]
fn a_graph_round_trips_through_a_g2o_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("graph.g2o");
    let graph = graph();
    write_g2o(&path, &graph).unwrap();
    let back = read_g2o(&path).unwrap();
    assert_eq!(back.poses.len(), graph.poses.len());
    for (a, b) in back.poses.iter().zip(&graph.poses) {
        assert!((a.to_homogeneous() - b.to_homogeneous()).abs().max() < 1e-9);
    }
    assert_eq!(back.edges.len(), graph.edges.len());
    for (a, b) in back.edges.iter().zip(&graph.edges) {
        assert_eq!((a.from, a.to, a.kind), (b.from, b.to, b.kind));
        assert!((a.information - b.information).abs().max() < 1e-6 * b.information.abs().max());
        assert!(
            (a.measurement.to_homogeneous() - b.measurement.to_homogeneous())
                .abs()
                .max()
                < 1e-9
        );
    }
}

#[test]
fn the_information_is_written_in_g2os_quaternion_coordinates() {
    // σ_rot = 0.05 rad is 400 in rotation-vector units, 4 x 400 on g2o's q.xyz.
    let text = graph_to_g2o(&graph());
    let edge = text
        .lines()
        .find(|l| l.starts_with("EDGE_SE3:QUAT 0 1"))
        .unwrap();
    let v: Vec<f64> = edge
        .split_whitespace()
        .skip(3)
        .map(|x| x.parse().unwrap())
        .collect();
    let upper = &v[7..];
    assert!((upper[0] - 100.0).abs() < 1e-9); // (x, x)
    assert!((upper[4] - 6.0).abs() < 1e-9); // (x, qy): 3 x 2
    assert!((upper[15] - 1600.0).abs() < 1e-9); // (qx, qx)
    assert!(text.ends_with("FIX 0\n"));
}

#[test]
fn malformed_files_name_the_file_and_line() {
    let path = Path::new("bad.g2o");
    let cases = [
        (
            "VERTEX_SE3:QUAT 0 0 0 0 0 0 0 1\nEDGE_SE3:QUAT 0 1 0 0 0\n",
            2,
            "expected 30 fields",
        ),
        (
            "VERTEX_SE3:QUAT 0 0 0 0 0 0 0 nan\n",
            1,
            "not a finite number",
        ),
        ("VERTEX_SE3:QUAT 0 0 0 0 0 0 0 2\n", 1, "unit length"),
        (
            "VERTEX_SE3:QUAT 0 0 0 0 0 0 0 1\nVERTEX_SE3:QUAT 0 1 0 0 0 0 0 1\n",
            2,
            "twice",
        ),
        ("VERTEX_SE2 0 0 0 0\n", 1, "unknown record"),
        (
            "VERTEX_SE3:QUAT 0 0 0 0 0 0 0 1\nVERTEX_SE3:QUAT 1 1 0 0 0 0 0 1\nFIX 1\n",
            3,
            "only vertex 0",
        ),
    ];
    for (text, line, reason) in cases {
        let err = graph_from_g2o(path, text).unwrap_err();
        let message = err.to_string();
        assert!(
            message.starts_with(&format!("bad.g2o:{line}:")),
            "{message}"
        );
        assert!(message.contains(reason), "{message}");
    }
    let mut edge_to_nowhere =
        String::from("VERTEX_SE3:QUAT 0 0 0 0 0 0 0 1\nEDGE_SE3:QUAT 0 3 0 0 0 0 0 0 1");
    edge_to_nowhere.push_str(&" 1".repeat(21));
    let err = graph_from_g2o(path, &edge_to_nowhere).unwrap_err();
    assert!(err.to_string().starts_with("bad.g2o:2:"), "{err}");
    assert!(
        read_g2o(Path::new("/nonexistent/graph.g2o"))
            .unwrap_err()
            .to_string()
            .contains("/nonexistent/graph.g2o")
    );
}

#[test]
fn a_huge_vertex_id_is_a_missing_vertex_not_an_allocation() {
    // Found in review of the fuzz target's input space: a vertex id of 999999999 made the
    // reader allocate 64 GB (one slot per id up to it) and abort the process.
    let path = Path::new("huge.g2o");
    let text = "VERTEX_SE3:QUAT 999999999 0 0 0 0 0 0 1\n";
    let err = graph_from_g2o(path, text).unwrap_err().to_string();
    assert!(
        err.starts_with("huge.g2o:") && err.contains("vertex 0 is missing"),
        "{err}"
    );
    let gap = "VERTEX_SE3:QUAT 0 0 0 0 0 0 0 1\nVERTEX_SE3:QUAT 2 0 0 0 0 0 0 1\n";
    let err = graph_from_g2o(path, gap).unwrap_err().to_string();
    assert!(err.contains("vertex 1 is missing"), "{err}");
    let shuffled = "VERTEX_SE3:QUAT 1 5 0 0 0 0 0 1\nVERTEX_SE3:QUAT 0 0 0 0 0 0 0 1\n";
    let graph = graph_from_g2o(path, shuffled).unwrap();
    assert_eq!(graph.poses.len(), 2);
    assert_eq!(graph.poses[1].translation.vector.x, 5.0);
}
