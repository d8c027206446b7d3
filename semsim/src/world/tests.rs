use super::*;
use crate::trajectory::Trajectory;

/// A world without traffic.
fn static_world(poses: &[Iso3], seed: u64) -> World {
    let config = WorldConfig {
        seed,
        moving_vehicles_per_km: 0.0,
        moving_people_per_km: 0.0,
        ..WorldConfig::default()
    };
    World::new(poses, 1.73, config)
}

fn centre(p: &Primitive) -> [f32; 3] {
    let c = p.shape.aabb().center();
    [c.x, c.y, c.z]
}

/// Fraction of `a`'s primitives with a primitive of `b` of the same class within `tol`.
fn shared(a: &[Primitive], b: &[Primitive], tol: f32) -> f64 {
    let hits = a
        .iter()
        .filter(|p| {
            let c = centre(p);
            b.iter().any(|q| {
                let d = centre(q);
                q.semantic == p.semantic
                    && (c[0] - d[0]).hypot(c[1] - d[1]).hypot(c[2] - d[2]) < tol
            })
        })
        .count();
    hits as f64 / a.len().max(1) as f64
}

/// `ps` moved by `-o` in x/y (into the frame of a place).
fn shifted(ps: &[Primitive], o: [f32; 2]) -> Vec<Primitive> {
    ps.iter()
        .map(|p| {
            let mut q = *p;
            match &mut q.shape {
                Shape::Box { center, .. } | Shape::Ellipsoid { center, .. } => {
                    center.x -= o[0];
                    center.y -= o[1];
                }
                Shape::Cylinder { base, .. } => {
                    base.x -= o[0];
                    base.y -= o[1];
                }
            }
            q
        })
        .collect()
}

fn xy(p: &Iso3) -> [f32; 2] {
    let t = p.translation.vector;
    [t.x as f32, t.y as f32]
}

#[test]
fn the_world_does_not_depend_on_the_driving_direction() {
    // The first lap, driven either way, seen from the middle of its first straight street
    // (a polyline's corners depend on where it was sampled).
    let poses = Trajectory::generated("04").lidar_poses();
    let lap: Vec<Iso3> = poses[..900].to_vec();
    let mut reversed = lap.clone();
    reversed.reverse();
    let (a, b) = (static_world(&lap, 3), static_world(&reversed, 3));
    let at = xy(&poses[120]);
    let pa = a.primitives_near(at, 60.0, 0.0);
    let pb = b.primitives_near(at, 60.0, 0.0);
    assert!(pa.len() > 100, "{}", pa.len());
    let rate = shared(&pa, &pb, 0.3);
    assert!(rate > 0.98, "{rate}");
    // Same ground classes and heights on both.
    let (mut same, mut level) = (0, 0);
    for k in 0..400 {
        let x = at[0] + (k % 20) as f32 * 3.0 - 30.0;
        let y = at[1] + (k / 20) as f32 * 3.0 - 30.0;
        same += usize::from(a.ground_class(x, y) == b.ground_class(x, y));
        level += usize::from((a.ground_height(x, y) - b.ground_height(x, y)).abs() < 0.02);
    }
    assert!(same >= 390, "{same} of 400");
    assert!(level >= 390, "{level} of 400");
}

#[test]
fn places_differ_and_seeds_give_disjoint_worlds() {
    let poses = Trajectory::generated("00").lidar_poses();
    let world = static_world(&poses, 0);
    let (p100, p200) = (xy(&poses[100]), xy(&poses[200]));
    let here = world.primitives_near(p100, 40.0, 0.0);
    let again = world.primitives_near(p100, 40.0, 0.0);
    assert_eq!(here, again);
    // 80 m further, in the frame of each place: few objects line up.
    let there = world.primitives_near(p200, 40.0, 0.0);
    let far = shared(&shifted(&here, p100), &shifted(&there, p200), 1.0);
    // Another seed at the same place: no more alike than two places of one world.
    let other = static_world(&poses, 1).primitives_near(p100, 40.0, 0.0);
    let seeds = shared(&here, &other, 1.0);
    eprintln!("shared objects: 80 m apart {far:.2}, other seed {seeds:.2}");
    assert!(far < 0.25, "{far}");
    assert!(seeds < 0.25, "{seeds}");
}

#[test]
fn parked_cars_come_and_go_as_configured() {
    let poses = Trajectory::generated("00").lidar_poses();
    let is_car = |p: &&Primitive| p.semantic == class::CAR;
    let mut cars = std::collections::BTreeMap::new();
    // Cars near places along the drive in 16 worlds, at two times an hour apart: the
    // object id names the world's spot and the stay.
    for seed in 5..21 {
        let world = static_world(&poses, seed);
        for t in [60.0f32, 3660.0] {
            for k in (0..poses.len()).step_by(100) {
                let mut near = Vec::new();
                world.layer_near(layers::Layer::Parked, xy(&poses[k]), 60.0, t, &mut near);
                for p in near.iter().filter(is_car) {
                    let spot = (seed, p.object & ((1 << 40) - 1));
                    cars.entry(spot).or_insert([None, None])[usize::from(t > 100.0)] =
                        Some(p.object);
                }
            }
        }
    }
    let world = static_world(&poses, 5);
    let config = &world.config().parked_cars;
    // Spots seen taken at 60 s that are free an hour later.
    let present: Vec<_> = cars.values().filter(|v| v[0].is_some()).collect();
    let vacated = present.iter().filter(|v| v[1].is_none()).count();
    let rate = vacated as f32 / present.len() as f32;
    let expected = config.vacated_probability(3600.0);
    let sigma = (expected * (1.0 - expected) / present.len() as f32).sqrt();
    eprintln!(
        "{} parked cars; {vacated} gone an hour later ({rate:.3}, expected {expected:.3})",
        present.len()
    );
    assert!(present.len() > 500, "{}", present.len());
    assert!(
        (rate - expected).abs() < 4.0 * sigma,
        "{rate} vs {expected}"
    );
    // A minute later, all but a few are the same cars.
    let minute: Vec<Primitive> = world.primitives_near(xy(&poses[300]), 60.0, 120.0);
    let before: Vec<Primitive> = world.primitives_near(xy(&poses[300]), 60.0, 60.0);
    let kept = shared(
        &before.iter().filter(is_car).copied().collect::<Vec<_>>(),
        &minute.iter().filter(is_car).copied().collect::<Vec<_>>(),
        0.01,
    );
    assert!(kept > 0.9, "{kept}");
}
