//! The semantic graph of a scan.

use crate::math::{Aabb, Iso3, Point3};

/// One object instance of a scan.
#[derive(Clone, Debug, PartialEq)]
pub struct Node {
    /// Node class index (into [`crate::ClassMap::node_classes`]).
    pub class: u8,
    /// Mean of the node's points, in the scan frame.
    pub centroid: Point3,
    /// Axis-aligned bounding box of the node's points.
    pub bbox: Aabb,
    /// Number of points of the node (0 for nodes read from files without counts).
    pub point_count: usize,
    /// Optional geometric descriptor (FPFH, 33 values) replacing the box as the node's
    /// geometry in the paper's ablation.
    pub descriptor: Option<Vec<f32>>,
}

impl Node {
    /// The box as the networks' 6 bbox channels: `[x_lo, x_hi, y_lo, y_hi, z_lo, z_hi]`.
    pub fn bbox_channels(&self) -> [f32; 6] {
        let (lo, hi) = (self.bbox.mins, self.bbox.maxs);
        [lo.x, hi.x, lo.y, hi.y, lo.z, hi.z]
    }

    /// A node of `class` with its centroid at `centre` and its box spanning `half` either
    /// side of it, of `point_count` points and without a descriptor.
    pub fn centred_box(class: u8, centre: [f32; 3], half: [f32; 3], point_count: usize) -> Node {
        let [x, y, z] = centre;
        let [hx, hy, hz] = half;
        Node {
            class,
            centroid: Point3::new(x, y, z),
            bbox: Node::bbox_from_channels([x - hx, x + hx, y - hy, y + hy, z - hz, z + hz]),
            point_count,
            descriptor: None,
        }
    }

    /// A box from the 6 bbox channels `[x_lo, x_hi, y_lo, y_hi, z_lo, z_hi]`.
    pub fn bbox_from_channels(c: [f32; 6]) -> Aabb {
        Aabb::new(
            parry3d::math::Vector::new(c[0], c[2], c[4]),
            parry3d::math::Vector::new(c[1], c[3], c[5]),
        )
    }
}

/// An undirected edge between two nodes whose closest points are near each other.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Edge {
    /// Index of the first node (the smaller index).
    pub from: u32,
    /// Index of the second node.
    pub to: u32,
    /// `1 - d / max_distance`, with `d` the distance between the nodes' closest points.
    pub weight: f32,
}

/// The semantic graph of one scan: its object instances and their adjacency.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SemanticGraph {
    /// Nodes, ordered by class, then instances by id, then clusters.
    pub nodes: Vec<Node>,
    /// Edges with `from < to`.
    pub edges: Vec<Edge>,
    /// The scan's pose (the KITTI camera-frame pose row), when known.
    pub pose: Option<Iso3>,
}

impl SemanticGraph {
    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Whether the graph has no nodes.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }
}
