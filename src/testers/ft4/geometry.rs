//! Procedural FT4 geometry: the 25 mm vessel and the 23.5 mm two-bladed twisted impeller.
//!
//! Axis = z in both. The vessel is an open-top faceted cylinder with a flat, fan-triangulated
//! base at z = 0, wound so its normals point into the vessel (towards the powder). Its
//! vertices lie on the nominal circle, so the middle of each wall facet is
//! R (1 − cos(π/segments)) closer to the axis (6.7 µm for 25 mm and 96 segments). Prefer the
//! analytic cylinder for the vessel wall in production; this mesh is for meshed-wall use,
//! tests and output.
//!
//! The impeller (no CAD of the Novartis blade is available) is the union of closed,
//! outward-wound parts, each watertight on its own: a solid of revolution for the hub and
//! shaft, and two blades at 180°. Each blade is a twisted slab: at height z its cross-section
//! is the rectangle [root, tip] × [−t/2, t/2] (radial × tangential), rotated about the axis
//! by φ(z) = φ_b + twist (z/H − 1/2). The tip corners lie exactly on the radius D/2 and the
//! root is buried inside the hub, so the parts overlap instead of being stitched.

use std::f64::consts::{FRAC_PI_2, PI, TAU};

use powdersim_systems::Vec3 as DVec3;
use serde::{Deserialize, Serialize};

use powdersim_systems::geometry::MeshError;
use powdersim_systems::geometry::TriangleMesh;

/// Upper bound on any segment count (keeps a typo from allocating gigabytes).
const MAX_SEGMENTS: u32 = 100_000;

/// Parameters of the FT4 test vessel (defaults: the 25 mm vessel).
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(default, deny_unknown_fields)]
pub struct VesselParams {
    /// Inner diameter, m (25 mm).
    pub inner_diameter: f64,
    /// Wall height above the base, m (72 mm).
    pub height: f64,
    /// Number of facets around the wall (96).
    pub segments: u32,
}

impl Default for VesselParams {
    fn default() -> Self {
        Self {
            inner_diameter: 0.025,
            height: 0.072,
            segments: 96,
        }
    }
}

/// Parameters of the FT4 two-bladed twisted impeller (defaults: the 23.5 mm blade).
///
/// Only the diameter is known from the thesis; the other defaults are assumptions that look
/// like the instrument's blade and are meant to be changed: a 3 mm hub (= shaft) radius, a
/// 1.5 mm thick, 8 mm tall blade twisted by 90° over its height (at the tip that is a blade
/// surface inclined about 21° to the horizontal, atan(H / (R·twist))), and a 75 mm shaft.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(default, deny_unknown_fields)]
pub struct BladeParams {
    /// Tip diameter, m (23.5 mm): the blade tip corners lie on this diameter.
    pub diameter: f64,
    /// Radius of the hub the blades grow from, m (3 mm).
    pub hub_radius: f64,
    /// Blade thickness (tangential), m (1.5 mm).
    pub blade_thickness: f64,
    /// Blade height along the axis, m (8 mm).
    pub axial_height: f64,
    /// Rotation of each blade's cross-section from its bottom to its top, rad (π/2).
    pub twist: f64,
    /// Radius of the shaft above the hub, m (3 mm).
    pub shaft_radius: f64,
    /// Length of the shaft above the blade top, m (75 mm; 0 = no shaft).
    pub shaft_length: f64,
    /// Subdivisions of a blade from root to tip (8).
    pub radial_segments: u32,
    /// Subdivisions of a blade along its height (16), which resolve the twist.
    pub axial_segments: u32,
    /// Facets around the hub and shaft (48, at least 8).
    pub around_segments: u32,
}

impl Default for BladeParams {
    fn default() -> Self {
        Self {
            diameter: 0.0235,
            hub_radius: 0.003,
            blade_thickness: 0.0015,
            axial_height: 0.008,
            twist: FRAC_PI_2,
            shaft_radius: 0.003,
            shaft_length: 0.075,
            radial_segments: 8,
            axial_segments: 16,
            around_segments: 48,
        }
    }
}

pub(crate) fn require(
    ok: bool,
    name: &'static str,
    value: f64,
    requirement: &'static str,
) -> Result<(), MeshError> {
    if ok {
        Ok(())
    } else {
        Err(MeshError::InvalidParameter {
            name,
            value,
            requirement,
        })
    }
}

pub(crate) fn positive(name: &'static str, value: f64) -> Result<(), MeshError> {
    require(
        value.is_finite() && value > 0.0,
        name,
        value,
        "must be finite and > 0 (metres)",
    )
}

pub(crate) fn segments(name: &'static str, value: u32, min: u32) -> Result<(), MeshError> {
    require(
        (min..=MAX_SEGMENTS).contains(&value),
        name,
        value as f64,
        "segment count out of range (see the field's doc for the minimum; at most 100 000)",
    )
}

/// A solid of revolution about z from an (r, z) profile; r = 0 points become single poles.
/// Traversed from the bottom of the axis, outside, to the top, the result is outward-wound.
pub(crate) fn lathe(profile: &[(f64, f64)], n: u32) -> TriangleMesh {
    let mut mesh = TriangleMesh::default();
    let rings: Vec<(u32, bool)> = profile
        .iter()
        .map(|&(r, z)| {
            let first = mesh.vertices.len() as u32;
            if r == 0.0 {
                mesh.vertices.push(DVec3::new(0.0, 0.0, z));
                (first, true)
            } else {
                for i in 0..n {
                    let a = TAU * i as f64 / n as f64;
                    mesh.vertices.push(DVec3::new(r * a.cos(), r * a.sin(), z));
                }
                (first, false)
            }
        })
        .collect();
    for pair in rings.windows(2) {
        let ((a, a_pole), (b, b_pole)) = (pair[0], pair[1]);
        for i in 0..n {
            let j = (i + 1) % n;
            match (a_pole, b_pole) {
                (true, true) => {}
                (true, false) => mesh.triangles.push([a, b + j, b + i]),
                (false, true) => mesh.triangles.push([a + i, a + j, b]),
                (false, false) => {
                    mesh.triangles.push([a + i, a + j, b + j]);
                    mesh.triangles.push([a + i, b + j, b + i]);
                }
            }
        }
    }
    mesh
}

/// The FT4 vessel: open-top cylinder, flat fan base at z = 0, normals pointing inwards.
pub fn ft4_vessel(params: &VesselParams) -> Result<TriangleMesh, MeshError> {
    positive("inner_diameter", params.inner_diameter)?;
    positive("height", params.height)?;
    segments("segments", params.segments, 3)?;
    let r = params.inner_diameter / 2.0;
    let mut mesh = lathe(&[(0.0, 0.0), (r, 0.0), (r, params.height)], params.segments);
    mesh.flip_winding();
    Ok(mesh)
}

/// The FT4 twisted two-bladed impeller with its hub and shaft; blade bottom at z = 0.
pub fn ft4_blade(params: &BladeParams) -> Result<TriangleMesh, MeshError> {
    let p = params;
    positive("diameter", p.diameter)?;
    positive("hub_radius", p.hub_radius)?;
    positive("blade_thickness", p.blade_thickness)?;
    positive("axial_height", p.axial_height)?;
    positive("shaft_radius", p.shaft_radius)?;
    require(
        p.twist.is_finite(),
        "twist",
        p.twist,
        "must be finite (radians)",
    )?;
    require(
        p.shaft_length.is_finite() && p.shaft_length >= 0.0,
        "shaft_length",
        p.shaft_length,
        "must be finite and >= 0 (metres)",
    )?;
    segments("radial_segments", p.radial_segments, 1)?;
    segments("axial_segments", p.axial_segments, 1)?;
    segments("around_segments", p.around_segments, 8)?;
    let radius = p.diameter / 2.0;
    let half_t = p.blade_thickness / 2.0;
    require(
        half_t <= 0.8 * p.hub_radius,
        "blade_thickness",
        p.blade_thickness,
        "must be at most 1.6 × hub_radius, so the blade root fits inside the hub",
    )?;
    let tip = (radius * radius - half_t * half_t).max(0.0).sqrt();
    require(
        p.hub_radius < tip,
        "hub_radius",
        p.hub_radius,
        "must be smaller than the tip radius (diameter / 2), or there is no blade",
    )?;
    require(
        p.shaft_radius <= radius,
        "shaft_radius",
        p.shaft_radius,
        "must not exceed diameter / 2",
    )?;
    let (h, top) = (p.axial_height, p.axial_height + p.shaft_length);
    let mut profile = vec![(0.0, 0.0), (p.hub_radius, 0.0), (p.hub_radius, h)];
    if p.shaft_length > 0.0 {
        if p.shaft_radius != p.hub_radius {
            profile.push((p.shaft_radius, h));
        }
        profile.push((p.shaft_radius, top));
    }
    profile.push((0.0, top));
    let mut mesh = lathe(&profile, p.around_segments);
    let root = 0.5 * (p.hub_radius * p.hub_radius - half_t * half_t).sqrt();
    for b in 0..2 {
        mesh.append(&twisted_slab(p, b as f64 * PI, root, tip));
    }
    Ok(mesh)
}

/// One closed, outward-wound twisted blade from radial position `root` to `tip`.
pub(crate) fn twisted_slab(p: &BladeParams, phase: f64, root: f64, tip: f64) -> TriangleMesh {
    let (nr, nz) = (p.radial_segments, p.axial_segments);
    let half_t = p.blade_thickness / 2.0;
    let u = |i: u32| root + (tip - root) * i as f64 / nr as f64;
    // Cross-section loop, counter-clockwise seen from +z: lower row root→tip, upper row back.
    let section: Vec<(f64, f64)> = (0..=nr)
        .map(|i| (u(i), -half_t))
        .chain((0..=nr).rev().map(|i| (u(i), half_t)))
        .collect();
    let l = section.len() as u32;
    let mut mesh = TriangleMesh::default();
    for k in 0..=nz {
        let s = k as f64 / nz as f64;
        let (sin, cos) = (phase + p.twist * (s - 0.5)).sin_cos();
        let z = p.axial_height * s;
        mesh.vertices.extend(
            section
                .iter()
                .map(|&(u, w)| DVec3::new(u * cos - w * sin, u * sin + w * cos, z)),
        );
    }
    let at = |k: u32, j: u32| k * l + j % l;
    for k in 0..nz {
        for j in 0..l {
            let (a, b, c, d) = (at(k, j), at(k, j + 1), at(k + 1, j + 1), at(k + 1, j));
            mesh.triangles.push([a, b, c]);
            mesh.triangles.push([a, c, d]);
        }
    }
    for (k, up) in [(0, false), (nz, true)] {
        for i in 0..nr {
            let (l0, l1) = (at(k, i), at(k, i + 1));
            let (u0, u1) = (at(k, l - 1 - i), at(k, l - 2 - i));
            let quad = [[l0, l1, u1], [l0, u1, u0]];
            for mut tri in quad {
                if !up {
                    tri.swap(1, 2);
                }
                mesh.triangles.push(tri);
            }
        }
    }
    mesh
}

#[cfg(test)]
mod tests {
    use super::*;

    fn max_radius(m: &TriangleMesh) -> f64 {
        m.vertices
            .iter()
            .map(|v| v.truncate().length())
            .fold(0.0, f64::max)
    }

    #[test]
    fn vessel_dimensions_and_inward_normals() {
        let p = VesselParams::default();
        let m = ft4_vessel(&p).unwrap();
        assert!(m.validate().is_empty());
        assert_eq!(m.triangles.len(), 3 * 96);
        let bb = m.bounding_box().unwrap();
        assert!((bb.max.z - 0.072).abs() < 1e-15 && bb.min.z == 0.0);
        assert!((max_radius(&m) - 0.0125).abs() < 1e-15);
        for t in 0..m.triangles.len() {
            let n = m.triangle_normal(t).unwrap();
            let c = m.corners(t).iter().sum::<DVec3>() / 3.0;
            if n.z.abs() > 0.5 {
                assert!(n.z > 0.999, "base normal must point up into the vessel");
            } else {
                assert!(
                    n.dot(c.truncate().extend(0.0)) < 0.0,
                    "wall normal must point to the axis"
                );
            }
        }
        // The open, inward-wound shell misses the top disc (A·H/3) of a closed prism of
        // volume A·H and is flipped: its signed volume is −(2/3)·A·H.
        let polygon_area = 0.5 * 96.0 * 0.0125f64.powi(2) * (TAU / 96.0).sin();
        let expected = -2.0 / 3.0 * polygon_area * 0.072;
        assert!((m.signed_volume() - expected).abs() < 1e-12 * expected.abs());
        assert!(!m.is_watertight(), "the top is open");
    }

    #[test]
    fn blade_is_watertight_outward_and_sized() {
        let p = BladeParams::default();
        let m = ft4_blade(&p).unwrap();
        assert!(m.validate().is_empty(), "{:?}", m.validate());
        assert!(m.is_watertight());
        assert!(m.signed_volume() > 0.0);
        assert!((max_radius(&m) - p.diameter / 2.0).abs() < 1e-12);
        let bb = m.bounding_box().unwrap();
        assert_eq!(bb.min.z, 0.0);
        assert!((bb.max.z - (p.axial_height + p.shaft_length)).abs() < 1e-15);
        // Each blade slab alone: closed, and its volume ≈ thickness × span × height
        // (a twisted slab keeps its cross-section area).
        let tip = ((p.diameter / 2.0).powi(2) - (p.blade_thickness / 2.0).powi(2)).sqrt();
        let root = 0.5 * (p.hub_radius.powi(2) - (p.blade_thickness / 2.0).powi(2)).sqrt();
        let slab = twisted_slab(&p, 0.0, root, tip);
        assert!(slab.is_watertight());
        let expected = p.blade_thickness * (tip - root) * p.axial_height;
        let rel = (slab.signed_volume() - expected).abs() / expected;
        assert!(rel < 0.02, "slab volume off by {rel}");
    }

    #[test]
    fn blade_winding_number_counts_the_parts_around_a_point() {
        let p = BladeParams::default();
        let m = ft4_blade(&p).unwrap();
        let w = |x: f64, y: f64, z: f64| m.winding_number(DVec3::new(x, y, z));
        let h = p.axial_height;
        // inside blade 0 at mid-height (its cross-section lies along +x there)
        assert!((w(0.008, 0.0, 0.5 * h) - 1.0).abs() < 1e-9);
        assert!((w(-0.008, 0.0, 0.5 * h) - 1.0).abs() < 1e-9, "blade 1");
        // between the blades, beyond the tip, below the hub: outside
        assert!(w(0.0, 0.008, 0.5 * h).abs() < 1e-9);
        assert!(w(0.0125, 0.0, 0.5 * h).abs() < 1e-9);
        assert!(w(0.0, 0.0, -1e-4).abs() < 1e-9);
        // the shaft, and the root of a blade buried in the hub (two parts)
        assert!((w(0.0, 0.0, h + 0.01) - 1.0).abs() < 1e-9);
        assert!((w(0.002, 0.0, 0.5 * h) - 2.0).abs() < 1e-9);
        assert!(
            (w(0.001, 0.0, 0.5 * h) - 1.0).abs() < 1e-9,
            "inside the root: hub only"
        );
        // just outside the slab's face (half-thickness 0.75 mm) at mid-height
        assert!(w(0.008, 0.8e-3, 0.5 * h).abs() < 1e-9);
        assert!((w(0.008, 0.7e-3, 0.5 * h) - 1.0).abs() < 1e-9);
    }

    #[test]
    fn blade_twist_and_variants() {
        // Twist: the tip's bottom and top centre lines differ by the twist angle.
        let p = BladeParams {
            shaft_length: 0.0,
            shaft_radius: 0.002,
            twist: -1.0,
            ..BladeParams::default()
        };
        let m = ft4_blade(&p).unwrap();
        assert!(m.is_watertight() && m.signed_volume() > 0.0);
        let q = BladeParams {
            shaft_radius: 0.002,
            ..BladeParams::default()
        };
        let m = ft4_blade(&q).unwrap();
        assert!(m.is_watertight() && m.signed_volume() > 0.0);
        let slab = twisted_slab(&q, 0.0, 0.001, 0.01);
        let tip_angle = |z: f64| {
            let pts: Vec<DVec3> = slab
                .vertices
                .iter()
                .filter(|v| v.z == z && v.truncate().length() > 0.0099)
                .copied()
                .collect();
            let mid = pts.iter().sum::<DVec3>() / pts.len() as f64;
            mid.y.atan2(mid.x)
        };
        let swept = tip_angle(q.axial_height) - tip_angle(0.0);
        assert!((swept - q.twist).abs() < 1e-12, "swept {swept}");
    }

    #[test]
    fn bad_parameters_are_errors() {
        let d = BladeParams::default();
        let bad = [
            BladeParams {
                diameter: f64::NAN,
                ..d.clone()
            },
            BladeParams {
                hub_radius: 0.02,
                ..d.clone()
            },
            BladeParams {
                blade_thickness: 0.01,
                ..d.clone()
            },
            BladeParams {
                axial_height: -1.0,
                ..d.clone()
            },
            BladeParams {
                twist: f64::INFINITY,
                ..d.clone()
            },
            BladeParams {
                around_segments: 3,
                ..d.clone()
            },
            BladeParams {
                radial_segments: 0,
                ..d.clone()
            },
            BladeParams {
                axial_segments: u32::MAX,
                ..d.clone()
            },
            BladeParams {
                shaft_radius: 0.02,
                ..d.clone()
            },
        ];
        for p in bad {
            let err = ft4_blade(&p).unwrap_err();
            assert!(err.to_string().starts_with("invalid parameter"), "{err}");
        }
        let v = VesselParams {
            segments: 2,
            ..VesselParams::default()
        };
        assert!(ft4_vessel(&v).is_err());
        let v = VesselParams {
            height: 0.0,
            ..VesselParams::default()
        };
        assert!(ft4_vessel(&v).is_err());
    }
}

#[cfg(test)]
#[path = "geometry_tests.rs"]
mod contact_tests;
