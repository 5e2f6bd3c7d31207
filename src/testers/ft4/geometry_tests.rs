//! The engine's sphere–mesh contacts on the FT4's own meshes (moved here with the meshes
//! from the engine's tri_contact tests): one contact per face at the vessel's corner,
//! one plane contact at its base and on the blade's flat top.

use super::*;
use powdersim_systems::geometry::{ContactMesh, Feature};

const R: f64 = 0.8e-3;

/// One contact of `mesh` with the sphere at `c`, equal to the plane (origin, normal)'s.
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

#[test]
fn the_vessel_base_centre_gives_one_plane_contact() {
    let vessel = ContactMesh::new(&ft4_vessel(&VesselParams::default()).unwrap()).unwrap();
    assert_plane_contact(
        &vessel,
        DVec3::Z * 0.5 * R,
        DVec3::ZERO,
        DVec3::Z,
        "vessel base centre",
    );
}

#[test]
fn vessel_corner_gets_one_contact_per_face() {
    let p = VesselParams::default();
    let cm = ContactMesh::new(&ft4_vessel(&p).unwrap()).unwrap();
    let n = p.segments as f64;
    let apothem = p.inner_diameter / 2.0 * (std::f64::consts::PI / n).cos();
    let delta = 0.05 * R;
    for (angle, what) in [(0.5, "mid-facet"), (1.0, "wall seam"), (17.3, "anywhere")] {
        let theta = std::f64::consts::TAU * angle / n;
        let dir = DVec3::new(theta.cos(), theta.sin(), 0.0);
        let c = dir * (apothem - (R - delta)) + DVec3::Z * (R - delta);
        let contacts = cm.contacts(c, R, 0.0).unwrap();
        assert_eq!(contacts.len(), 2, "{what}: {contacts:#?}");
        let base = contacts
            .iter()
            .find(|k| k.normal.z > 0.99)
            .expect("base contact");
        let wall = contacts
            .iter()
            .find(|k| k.normal.z.abs() < 1e-12)
            .expect("wall contact");
        assert!(
            matches!(base.feature, Feature::Face(_)) && matches!(wall.feature, Feature::Face(_))
        );
        assert!((base.overlap - delta).abs() < 1e-12 * delta, "{what}");
        assert!(
            wall.normal.dot(dir) < -0.99,
            "{what}: wall normal must point inwards"
        );
        if angle == 0.5 {
            assert!((wall.overlap - delta).abs() < 1e-12 * delta, "{what}");
        }
    }
}

#[test]
fn sphere_on_the_blade_top_gets_one_contact() {
    let p = BladeParams::default();
    let cm = ContactMesh::new(&ft4_blade(&p).unwrap()).unwrap();
    // Above the middle of a blade's flat top cap (rotated by twist/2 at the top).
    let (sin, cos) = (p.twist / 2.0).sin_cos();
    for (u, w) in [(0.007, 0.0), (0.009, 0.0004), (0.0114, -0.0007)] {
        let top = DVec3::new(u * cos - w * sin, u * sin + w * cos, p.axial_height);
        assert_plane_contact(&cm, top + DVec3::Z * 0.6 * R, top, DVec3::Z, "blade top");
    }
}
