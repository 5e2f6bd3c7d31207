//! Acceptance tests of the sphere–mesh contact de-duplication.

use glam::{DQuat, DVec3};
use parry3d_f64::query::PointQuery;
use parry3d_f64::shape::{FeatureId, Triangle};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::mesh::TriangleMesh;
use super::tri_contact::*;

const R: f64 = 0.8e-3;

/// A square floor at z = 0, side 2·half, n×n cells of two triangles with alternating
/// diagonals (so 4 or 8 triangles meet at interior vertices).
fn floor(n: u32, half: f64) -> TriangleMesh {
    let h = 2.0 * half / n as f64;
    let mut m = TriangleMesh::default();
    for j in 0..=n {
        for i in 0..=n {
            m.vertices
                .push(DVec3::new(-half + i as f64 * h, -half + j as f64 * h, 0.0));
        }
    }
    let id = |i: u32, j: u32| j * (n + 1) + i;
    for j in 0..n {
        for i in 0..n {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i, j + 1), id(i + 1, j + 1));
            if (i + j) % 2 == 0 {
                m.triangles.extend([[a, b, d], [a, d, c]]);
            } else {
                m.triangles.extend([[a, b, c], [b, d, c]]);
            }
        }
    }
    m
}

/// A flat fan of `n` triangles around the origin (n triangles meet at vertex 0).
fn fan(n: u32, radius: f64) -> TriangleMesh {
    let mut m = TriangleMesh::new(vec![DVec3::ZERO], vec![]);
    for i in 0..n {
        let a = std::f64::consts::TAU * i as f64 / n as f64;
        m.vertices.push(DVec3::new(a.cos(), a.sin(), 0.0) * radius);
        m.triangles.push([0, 1 + i, 1 + (i + 1) % n]);
    }
    m
}

/// Axis-aligned box [0, s]³, outward-wound, 12 triangles.
fn cube(s: f64) -> TriangleMesh {
    let v = (0..8)
        .map(|i| DVec3::new((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64) * s)
        .collect();
    let t = vec![
        [0, 2, 1],
        [1, 2, 3],
        [4, 5, 6],
        [5, 7, 6],
        [0, 1, 4],
        [1, 5, 4],
        [2, 6, 3],
        [3, 6, 7],
        [0, 4, 2],
        [2, 4, 6],
        [1, 3, 5],
        [3, 7, 5],
    ];
    TriangleMesh::new(v, t)
}

/// Options without the normal-angle merge: only feature rules and coincidence remain.
fn no_angle_merge() -> ContactOptions {
    ContactOptions {
        merge_angle: 0.0,
        ..ContactOptions::default()
    }
}

/// Asserts exactly one contact equal to that of the plane through `origin` with `normal`.
fn assert_plane_contact(mesh: &ContactMesh, c: DVec3, origin: DVec3, normal: DVec3, what: &str) {
    let contacts = mesh.contacts(c, R, 0.0).unwrap();
    assert_eq!(contacts.len(), 1, "{what}: at {c:?}: {contacts:#?}");
    let expected = R - (c - origin).dot(normal);
    let got = contacts[0];
    assert!(
        (got.overlap - expected).abs() <= 1e-12 * expected,
        "{what}: overlap {} vs plane {expected}",
        got.overlap
    );
    assert!(
        (got.normal - normal).length() <= 1e-12,
        "{what}: normal {:?}",
        got.normal
    );
}

/// Probe points on a floor: every interior vertex, points exactly on shared edges and random.
fn floor_probes(m: &TriangleMesh, half: f64, rng: &mut ChaCha8Rng) -> Vec<(DVec3, &'static str)> {
    let inner = |v: &DVec3| v.x.abs() < half - R && v.y.abs() < half - R;
    let mut probes: Vec<(DVec3, &str)> = Vec::new();
    probes.extend(
        m.vertices
            .iter()
            .filter(|v| inner(v))
            .take(400)
            .map(|&v| (v, "vertex")),
    );
    for tri in m.triangles.iter().take(600) {
        for k in 0..3 {
            let (a, b) = (
                m.vertices[tri[k] as usize],
                m.vertices[tri[(k + 1) % 3] as usize],
            );
            let mid = a.lerp(b, 0.37);
            if inner(&mid) {
                probes.push((mid, "edge"));
            }
            // On an axis-aligned edge the probe is exactly on the line.
            if a.x == b.x && inner(&a.midpoint(b)) {
                probes.push((DVec3::new(a.x, a.y + 0.29 * (b.y - a.y), 0.0), "exact edge"));
            }
        }
    }
    for _ in 0..400 {
        let lim = half - R;
        let p = DVec3::new(
            rng.random_range(-lim..lim),
            rng.random_range(-lim..lim),
            0.0,
        );
        probes.push((p, "random"));
    }
    probes
}

#[test]
fn flat_floor_of_2_200_20000_triangles_gives_one_plane_contact() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let half = 0.01;
    for n in [1, 10, 100] {
        let m = floor(n, half);
        assert_eq!(m.triangles.len(), 2 * (n * n) as usize);
        for options in [ContactOptions::default(), no_angle_merge()] {
            let cm = ContactMesh::with_options(&m, options).unwrap();
            for (p, what) in floor_probes(&m, half, &mut rng) {
                for height in [0.3 * R, 0.7 * R, 0.999 * R] {
                    let c = p + DVec3::Z * height;
                    assert_plane_contact(&cm, c, DVec3::ZERO, DVec3::Z, what);
                    // Below the floor: two-sided wall, normal flipped.
                    let below = p - DVec3::Z * height;
                    assert_plane_contact(&cm, below, DVec3::ZERO, -DVec3::Z, what);
                }
            }
        }
    }
}

#[test]
fn tilted_floor_matches_its_plane() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let half = 0.01;
    let q = DQuat::from_euler(glam::EulerRot::XYZ, 0.3, -0.7, 1.1);
    let origin = DVec3::new(0.013, -0.021, 0.0472);
    let flat = floor(10, half);
    let mut m = flat.clone();
    for v in &mut m.vertices {
        *v = q * *v + origin;
    }
    let cm = ContactMesh::new(&m).unwrap();
    let normal = q * DVec3::Z;
    for (p, what) in floor_probes(&flat, half, &mut rng) {
        let c = q * (p + DVec3::Z * 0.6 * R) + origin;
        let contacts = cm.contacts(c, R, 0.0).unwrap();
        assert_eq!(contacts.len(), 1, "{what}");
        let expected = R - (c - origin).dot(normal);
        assert!(
            (contacts[0].overlap - expected).abs() <= 1e-12 * expected,
            "{what}"
        );
        assert!((contacts[0].normal - normal).length() <= 1e-12, "{what}");
    }
}

#[test]
fn many_triangles_meeting_at_a_vertex_give_one_contact() {
    for n in [3, 96, 1000] {
        let cm = ContactMesh::with_options(&fan(n, 0.01), no_angle_merge()).unwrap();
        for c in [
            DVec3::new(0.0, 0.0, 0.5 * R),
            DVec3::new(1e-5, -2e-5, 0.9 * R),
        ] {
            assert_plane_contact(&cm, c, DVec3::ZERO, DVec3::Z, "fan");
        }
    }
}

#[test]
fn rolling_across_flat_seams_keeps_one_contact() {
    let half = 0.01;
    let m = floor(100, half);
    for options in [ContactOptions::default(), no_angle_merge()] {
        let cm = ContactMesh::with_options(&m, options).unwrap();
        // Along a grid line (through vertices and along edges) and across the diagonals.
        let line_y = m.vertices[(101 * 50) as usize].y;
        let paths = [
            (
                DVec3::new(-0.005, line_y, 0.0),
                DVec3::new(0.005, line_y, 0.0),
            ),
            (
                DVec3::new(-0.005, -0.005, 0.0),
                DVec3::new(0.005, 0.005, 0.0),
            ),
            (
                DVec3::new(-0.004, 0.003, 0.0),
                DVec3::new(0.0043, -0.0021, 0.0),
            ),
        ];
        for (from, to) in paths {
            let steps = 3000;
            for s in 0..=steps {
                let c = from.lerp(to, s as f64 / steps as f64) + DVec3::Z * 0.75 * R;
                assert_plane_contact(&cm, c, DVec3::ZERO, DVec3::Z, "rolling");
            }
        }
    }
}

#[test]
fn rolling_over_a_convex_ridge_has_a_continuous_normal() {
    // Two planes meeting at a 20° ridge along y (x = 0, z = 0), 4 triangles each side.
    let slope = 10f64.to_radians().tan();
    let z = |x: f64| -slope * x.abs();
    let xs = [-0.01, -0.005, 0.0, 0.005, 0.01];
    let mut m = TriangleMesh::default();
    for &x in &xs {
        for y in [-0.01, 0.01] {
            m.vertices.push(DVec3::new(x, y, z(x)));
        }
    }
    for i in 0..4u32 {
        let (a, b, c, d) = (2 * i, 2 * i + 2, 2 * i + 1, 2 * i + 3);
        m.triangles.extend([[a, b, d], [a, d, c]]);
    }
    let cm = ContactMesh::new(&m).unwrap();
    let steps = 4000;
    let mut previous: Option<(DVec3, SurfaceContact)> = None;
    let mut kinds = [0usize; 2];
    for s in 0..=steps {
        let x = -0.003 + 0.006 * s as f64 / steps as f64;
        // 0.7 R from the faces away from the ridge, 0.711 R from the ridge line above it.
        let c = DVec3::new(x, 0.0013, 0.7 * R / 10f64.to_radians().cos() + z(x));
        let contacts = cm.contacts(c, R, 0.0).unwrap();
        assert_eq!(contacts.len(), 1, "x = {x}: {contacts:#?}");
        let k = contacts[0];
        kinds[matches!(k.feature, Feature::Edge(..)) as usize] += 1;
        if let Some((pc, p)) = previous {
            let step = c.distance(pc);
            let dist = R - k.overlap;
            assert!(
                (k.normal - p.normal).length() <= 1.01 * step / dist,
                "normal jump at {x}: {p:?} -> {k:?}"
            );
            assert!(
                (k.overlap - p.overlap).abs() <= 1.01 * step,
                "overlap jump at {x}"
            );
        }
        previous = Some((c, k));
    }
    assert!(
        kinds[0] > 0 && kinds[1] > 0,
        "the path must cross face and edge regions: {kinds:?}"
    );
}

#[test]
fn convex_box_edge_and_corner() {
    let s = 0.01;
    let cm = ContactMesh::new(&cube(s)).unwrap();
    // Outside the top edge y = 0, z = s, 45° out: the edge's Voronoi region.
    let d = 0.8 * R;
    let c = DVec3::new(0.37 * s, -d / 2f64.sqrt(), s + d / 2f64.sqrt());
    let contacts = cm.contacts(c, R, 0.0).unwrap();
    assert_eq!(contacts.len(), 1, "{contacts:#?}");
    assert!(
        matches!(contacts[0].feature, Feature::Edge(..)),
        "{contacts:#?}"
    );
    assert!((contacts[0].overlap - (R - d)).abs() < 1e-12 * R);
    let n = DVec3::new(0.0, -1.0, 1.0).normalize();
    assert!((contacts[0].normal - n).length() < 1e-12);
    // Outside a corner: one vertex contact.
    let c = DVec3::splat(s) + DVec3::ONE * (0.5 * R / 3f64.sqrt());
    let contacts = cm.contacts(c, R, 0.0).unwrap();
    assert_eq!(contacts.len(), 1, "{contacts:#?}");
    assert_eq!(contacts[0].feature, Feature::Vertex(7));
    // Exactly over the top face's diagonal: one contact, normal +z.
    let contacts = cm
        .contacts(DVec3::new(0.5 * s, 0.5 * s, s + 0.5 * R), R, 0.0)
        .unwrap();
    assert_eq!(contacts.len(), 1);
    assert_eq!(contacts[0].normal, DVec3::Z);
    // Off the diagonal: a face contact.
    let contacts = cm
        .contacts(DVec3::new(0.3 * s, 0.6 * s, s + 0.5 * R), R, 0.0)
        .unwrap();
    assert_eq!(contacts.len(), 1);
    assert!(matches!(contacts[0].feature, Feature::Face(_)));
}

#[test]
fn reach_reports_near_contacts_with_negative_overlap() {
    let cm = ContactMesh::new(&floor(10, 0.01)).unwrap();
    let c = DVec3::new(0.001, 0.002, 1.5 * R);
    assert!(cm.contacts(c, R, 0.0).unwrap().is_empty());
    let near = cm.contacts(c, R, R).unwrap();
    assert_eq!(near.len(), 1);
    assert!((near[0].overlap + 0.5 * R).abs() < 1e-15);
    for (c, r, reach) in [
        (DVec3::NAN, R, 0.0),
        (DVec3::ZERO, 0.0, 0.0),
        (DVec3::ZERO, R, -1.0),
        (DVec3::ZERO, f64::INFINITY, 0.0),
    ] {
        assert!(cm.contacts(c, r, reach).is_err());
    }
}

#[test]
fn adjacency_welds_unshared_vertices() {
    // The same floor as a triangle soup: every triangle has its own three vertices.
    let m = floor(10, 0.01);
    let soup = TriangleMesh::new(
        (0..m.triangles.len()).flat_map(|t| m.corners(t)).collect(),
        (0..m.triangles.len() as u32)
            .map(|t| [3 * t, 3 * t + 1, 3 * t + 2])
            .collect(),
    );
    let cm = ContactMesh::with_options(&soup, no_angle_merge()).unwrap();
    assert_eq!(cm.edge_triangles(0, 1).len(), 2);
    for v in m
        .vertices
        .iter()
        .filter(|v| v.x.abs() < 0.009 && v.y.abs() < 0.009)
    {
        assert_plane_contact(
            &cm,
            *v + DVec3::Z * 0.5 * R,
            DVec3::ZERO,
            DVec3::Z,
            "soup vertex",
        );
    }
}

#[test]
fn closest_point_agrees_with_parry() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut v = || DVec3::new(rng.random(), rng.random(), rng.random()) * 2.0 - DVec3::ONE;
    let mut same_feature = 0;
    for _ in 0..20_000 {
        let (a, b, c, p) = (v(), v(), v(), v() * 2.0);
        let (q, feature) = closest_point_on_triangle(p, a, b, c);
        let tri = Triangle::new(a, b, c);
        let (proj, fid) = tri.project_local_point_and_get_feature(p);
        assert!(
            (q - proj.point).length() < 1e-9,
            "{q:?} vs {:?}",
            proj.point
        );
        let matches = match (feature, fid) {
            (TriFeature::Face, FeatureId::Face(_)) => true,
            (TriFeature::Vertex(k), FeatureId::Vertex(j)) => k as u32 == j,
            (TriFeature::Edge(k), FeatureId::Edge(j)) => k as u32 == j,
            _ => false,
        };
        same_feature += matches as usize;
        assert!((q.distance(p) - tri.distance_to_local_point(p, true)).abs() < 1e-9);
    }
    // parry's feature ids are informative only; record how often they agree.
    println!("parry feature ids agree with ours in {same_feature} of 20000 random cases");
}

#[test]
#[ignore = "timing; run with --ignored --nocapture"]
fn measure_query_cost() {
    let cases = [("floor 20000", floor(100, 0.01))];
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for (name, m) in cases {
        let cm = ContactMesh::new(&m).unwrap();
        let bb = m.bounding_box().unwrap();
        let centres: Vec<DVec3> = (0..100_000)
            .map(|_| bb.min + bb.size() * DVec3::new(rng.random(), rng.random(), rng.random()))
            .map(|c| {
                if name.starts_with("floor") {
                    DVec3::new(c.x, c.y, 0.7 * R)
                } else {
                    c
                }
            })
            .collect();
        let (mut scratch, mut out, mut total) = (ContactScratch::default(), Vec::new(), 0);
        let start = std::time::Instant::now();
        for &c in &centres {
            total += cm
                .sphere_contacts(c, R, 0.0, &mut scratch, &mut out)
                .unwrap();
        }
        let ns = start.elapsed().as_nanos() as f64 / centres.len() as f64;
        let start = std::time::Instant::now();
        let mut leaves = 0;
        for &c in &centres {
            let h = DVec3::splat(R);
            let aabb = parry3d_f64::bounding_volume::Aabb::new(c - h, c + h);
            leaves += cm.trimesh().bvh().intersect_aabb(&aabb).count();
        }
        let bvh_ns = start.elapsed().as_nanos() as f64 / centres.len() as f64;
        println!(
            "{name}: BVH query alone {bvh_ns:.0} ns, {} candidates/query",
            leaves / centres.len()
        );
        println!(
            "{name}: {} triangles, {ns:.0} ns/query, {total} contacts",
            cm.num_triangles()
        );
    }
}
