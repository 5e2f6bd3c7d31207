use super::*;
use std::f64::consts::PI;

const R: f64 = 0.8e-3;

/// Simple-cubic layers of spheres of radius R, spacing 2R, in a square `k` × `k` sites
/// wide from the origin, the lowest layer on the floor z = 0.
fn cubic(k: usize, layers: usize) -> Vec<(Vec3, f64)> {
    let mut p = Vec::new();
    for l in 0..layers {
        for j in 0..k {
            for i in 0..k {
                let c = Vec3::new(
                    R + 2.0 * R * i as f64,
                    R + 2.0 * R * j as f64,
                    R + 2.0 * R * l as f64,
                );
                p.push((c, R));
            }
        }
    }
    p
}

/// As [`cubic`], kept to the sites inside a 25 mm circle centred in the square.
fn cubic_in_vessel(layers: usize) -> Vec<(Vec3, f64)> {
    let k = (25e-3 / (2.0 * R)).floor() as usize;
    let centre = Vec3::new(k as f64 * R, k as f64 * R, 0.0);
    cubic(k, layers)
        .into_iter()
        .filter(|(c, r)| (*c - centre).truncate().length() + r <= 12.5e-3)
        .collect()
}

#[test]
fn a_flat_layer_gives_its_top() {
    let layer = cubic(12, 1);
    let s = bed_surface(&layer).unwrap();
    assert!((s - 2.0 * R).abs() < 1e-15, "surface {s}");
    assert_eq!(highest_top(&layer), Some(2.0 * R));
    assert_eq!(lowest_bottom(&layer), Some(0.0));
    // any column width wide enough to hold a particle in each column
    for w in [2.0 * R, 2.5 * R, 5.0 * R, 9.0 * R] {
        let s = surface_height(&layer, w).unwrap();
        assert!((s - 2.0 * R).abs() < 1e-15, "width {w}: surface {s}");
    }
}

#[test]
fn one_particle_on_top_barely_moves_the_surface_but_lifts_the_highest_top_by_a_diameter() {
    let mut bed = cubic_in_vessel(3);
    let (s0, top0) = (bed_surface(&bed).unwrap(), highest_top(&bed).unwrap());
    // in the hollow between four top-layer spheres near the middle
    let (x, y) = (8.0 * 2.0 * R, 8.0 * 2.0 * R);
    let z = 5.0 * R + (2.0f64.sqrt() * R);
    bed.push((Vec3::new(x, y, z), R));
    let (s1, top1) = (bed_surface(&bed).unwrap(), highest_top(&bed).unwrap());
    let d = 2.0 * R;
    assert!(
        (top1 - top0) > 0.7 * d,
        "the highest top moves by most of a diameter: {} d",
        (top1 - top0) / d
    );
    assert!(
        (s1 - s0).abs() < 0.02 * d,
        "the surface moved by {} d",
        (s1 - s0) / d
    );
    // sitting on top of a sphere instead lifts the highest top by a whole diameter
    let mut on_top = cubic_in_vessel(3);
    on_top.push((Vec3::new(15.0 * R, 15.0 * R, 7.0 * R), R));
    assert!((highest_top(&on_top).unwrap() - top0 - d).abs() < 1e-12);
    let s2 = bed_surface(&on_top).unwrap();
    assert!(
        (s2 - s0).abs() < 0.02 * d,
        "surface moved by {} d",
        (s2 - s0) / d
    );
}

#[test]
fn empty_input_gives_none_without_panicking() {
    assert_eq!(surface_height(&[], 1e-3), None);
    assert_eq!(bed_surface(&[]), None);
    assert_eq!(highest_top(&[]), None);
    assert_eq!(lowest_bottom(&[]), None);
    assert_eq!(measure(&[], 1e-4, 0.0), None);
    assert_eq!(speeds([]), (0.0, 0.0));
    assert_eq!(packing_fraction(&[], 1e-4, 0.0, 0.01), Some(0.0));
    // a degenerate layer or a bad column width gives no figure
    let one = [(Vec3::new(0.0, 0.0, R), R)];
    assert_eq!(packing_fraction(&one, 1e-4, 0.0, 0.0), None);
    assert_eq!(packing_fraction(&one, 0.0, 0.0, 0.01), None);
    assert_eq!(surface_height(&one, 0.0), None);
    assert_eq!(surface_height(&one, f64::NAN), None);
}

#[test]
fn cap_volumes() {
    let full = 4.0 / 3.0 * PI * R.powi(3);
    assert_eq!(volume_below(0.0, R, -R), 0.0);
    assert!((volume_below(0.0, R, R) - full).abs() < 1e-20);
    assert!((volume_below(0.0, R, 5.0 * R) - full).abs() < 1e-20);
    assert!((volume_below(0.0, R, 0.0) - 0.5 * full).abs() < 1e-20);
    // a cap of height R/2: π a² (3R − a)/3
    let a = 0.5 * R;
    assert!((volume_below(0.0, R, -0.5 * R) - PI * a * a * (3.0 * R - a) / 3.0).abs() < 1e-22);
}

#[test]
fn simple_cubic_packing_is_pi_over_six() {
    let k = 10;
    let bed = cubic(k, 4);
    let area = (k as f64 * 2.0 * R).powi(2);
    let s = bed_surface(&bed).unwrap();
    assert!((s - 8.0 * R).abs() < 1e-15);
    let phi = packing_fraction(&bed, area, 0.0, s).unwrap();
    assert!((phi - PI / 6.0).abs() < 1e-12, "packing {phi}");
    // a plane through the top layer's centres counts half of it: still π/6
    let half = packing_fraction(&bed, area, 0.0, 7.0 * R).unwrap();
    assert!((half - PI / 6.0).abs() < 1e-12, "packing {half}");
    // measure() puts them together
    let with_v: Vec<_> = bed
        .iter()
        .enumerate()
        .map(|(i, (c, r))| (*c, *r, Vec3::new(if i == 0 { 0.3 } else { 0.1 }, 0.0, 0.0)))
        .collect();
    let m = measure(&with_v, area, 0.0).unwrap();
    assert!((m.packing - PI / 6.0).abs() < 1e-12);
    assert_eq!(m.max_speed, 0.3);
    let n = bed.len() as f64;
    assert!((m.mean_speed - (0.3 + 0.1 * (n - 1.0)) / n).abs() < 1e-15);
}

#[test]
fn vessel_area() {
    assert!((cross_section_area(0.025) - PI * 0.0125 * 0.0125).abs() < 1e-18);
}
