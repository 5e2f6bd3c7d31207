//! Tests of the picture's geometry: the view, the colour map, the cut and the depth order.

use super::*;

#[test]
fn the_front_view_puts_z_up_and_depth_away_from_the_viewer() {
    let v = View::front(0.3);
    assert!(v.up.z > 0.9 && v.forward.y > 0.9);
    assert!(v.right.dot(v.up).abs() < 1e-15 && v.up.dot(v.forward).abs() < 1e-15);
    assert!(v.behind_cut(Vec3::new(0.0, 0.01, 0.0), Vec3::ZERO));
    assert!(!v.behind_cut(Vec3::new(0.0, -0.01, 0.0), Vec3::ZERO));
}

#[test]
fn colour_map_runs_from_dark_purple_to_yellow_and_clamps() {
    assert_eq!(speed_colour(0.0, 0.0, 1.0), RGBColor(68, 1, 84));
    assert_eq!(speed_colour(1.0, 0.0, 1.0), RGBColor(253, 231, 37));
    assert_eq!(speed_colour(5.0, 0.0, 1.0), RGBColor(253, 231, 37));
    assert_eq!(speed_colour(0.5, 0.0, 1.0), RGBColor(33, 145, 140));
}

#[test]
fn the_front_half_of_a_cut_body_is_left_out_and_shapes_go_far_to_near() {
    let ring: Vec<Vec3> = (0..8)
        .flat_map(|k| {
            let a = std::f64::consts::TAU * f64::from(k) / 8.0;
            let p = Vec3::new(a.cos(), a.sin(), 0.0);
            [p, p + Vec3::Z]
        })
        .collect();
    let triangles: Vec<[usize; 3]> = (0..8)
        .map(|k| [2 * k, 2 * k + 1, (2 * k + 2) % 16])
        .collect();
    let scene = Scene {
        bodies: vec![Body {
            vertices: ring,
            triangles,
            cut: true,
        }],
        centres: vec![Vec3::new(0.0, 0.5, 0.5), Vec3::new(0.0, -0.5, 0.5)],
        radii: vec![0.1; 2],
        speeds: vec![1.0, 2.0],
        ..Default::default()
    };
    let list = shapes(&scene, &View::front(0.0));
    // pieces of at most a particle radius (0.1), all behind the cut plane y = 0
    let tris: Vec<(f64, [(f64, f64); 3])> = list
        .iter()
        .filter_map(|(d, s)| match s {
            Shape::Tri(p, _) => Some((*d, *p)),
            Shape::Disc(..) => None,
        })
        .collect();
    assert!(!tris.is_empty());
    assert!(
        tris.iter().all(|(d, _)| *d >= 0.0),
        "a piece in front of the cut"
    );
    let edge = |a: (f64, f64), b: (f64, f64)| (a.0 - b.0).hypot(a.1 - b.1);
    assert!(tris
        .iter()
        .all(|(_, p)| edge(p[0], p[1]).max(edge(p[1], p[2])).max(edge(p[2], p[0])) <= 0.1 + 1e-12));
    let discs = list
        .iter()
        .filter(|(_, s)| matches!(s, Shape::Disc(..)))
        .count();
    assert_eq!(discs, 1, "the particle in front of the cut is left out");
    assert!(list.windows(2).all(|w| w[0].0 >= w[1].0));
}
