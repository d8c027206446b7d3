//! Defect 9: a class map's cluster tolerance of 1e-10 m or less made the clustering's cell
//! keys (`i32`, cells of `tolerance / sqrt(3)`) saturate a fraction of a millimetre from
//! the sensor, and the clusters collapsed silently. Now a tolerance below 1 mm
//! (`semgraph::MIN_CLUSTER_TOLERANCE`) is refused when the map is read, naming the file and
//! the node class.

use super::{Scratch, args, refused};

#[test]
fn graphs_refuses_a_class_map_with_a_tolerance_too_small_for_the_cells() {
    let sc = Scratch::new();
    let mut map: serde_json::Value =
        serde_json::from_str(&semgraph::ClassMap::semantic_kitti().to_json().unwrap()).unwrap();
    map["node_classes"][0]["cluster"]["tolerance"] = serde_json::json!(1e-10);
    let map = sc.file("map.json", map.to_string());
    let mut a = args(&["graphs", "--dataset", &sc.at("data"), "--sequence", "00"]);
    a.extend(args(&["--out", &sc.at("g"), "--class-map", &map]));
    refused(
        &a,
        &["map.json", "car: cluster tolerance", "at least 0.001"],
        &sc.path("g"),
    );
}
