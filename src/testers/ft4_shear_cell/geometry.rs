//! The generated FT4 shear head: a flat plate with radial vanes underneath and a shaft
//! above, axis z, the plate's underside (the vanes' roots) at z = 0 and the vanes
//! reaching down to z = −`vane_height`.
//!
//! Freeman does not publish the head's drawing; the defaults are a choice that looks like
//! the 25 mm vessel's 24 mm head and are meant to be changed: 18 vanes 2 mm tall and
//! 0.5 mm thick from 3 mm out to the rim, a 2 mm plate and a 3 mm shaft. Each part is a
//! closed, outward-wound solid on its own (the vanes reach into the plate, so the parts
//! overlap instead of being stitched), as the FT4 blade is built.

use crate::testers::ft4::geometry::{
    lathe, positive, require, segments, twisted_slab, BladeParams,
};
use powdersim_systems::geometry::{MeshError, TriangleMesh};
use powdersim_systems::Vec3 as DVec3;
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

/// Parameters of the shear head (defaults: the 24 mm head of the 25 mm vessel).
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(default, deny_unknown_fields)]
pub struct ShearHeadParams {
    /// Outer diameter, m (24 mm): the plate's rim and the vanes' outer corners.
    pub diameter: f64,
    /// Plate thickness, m (2 mm).
    pub plate_thickness: f64,
    /// Number of radial vanes (18).
    pub vanes: u32,
    /// Vane height below the plate, m (2 mm).
    pub vane_height: f64,
    /// Vane thickness (tangential), m (0.5 mm).
    pub vane_thickness: f64,
    /// Radius at which the vanes begin, m (3 mm).
    pub vane_inner_radius: f64,
    /// Shaft radius, m (3 mm).
    pub shaft_radius: f64,
    /// Shaft length above the plate, m (20 mm; 0 = no shaft).
    pub shaft_length: f64,
    /// Facets around the plate and shaft (96, at least 8).
    pub around_segments: u32,
}

impl Default for ShearHeadParams {
    fn default() -> Self {
        ShearHeadParams {
            diameter: 0.024,
            plate_thickness: 0.002,
            vanes: 18,
            vane_height: 0.002,
            vane_thickness: 0.0005,
            vane_inner_radius: 0.003,
            shaft_radius: 0.003,
            shaft_length: 0.02,
            around_segments: 96,
        }
    }
}

impl ShearHeadParams {
    /// The radius over which the shear stress is taken (the vanes' outer radius), m.
    pub fn radius(&self) -> f64 {
        self.diameter / 2.0
    }
}

/// The shear head as one mesh (plate + shaft, and the vanes), outward-wound.
pub fn ft4_shear_head(p: &ShearHeadParams) -> Result<TriangleMesh, MeshError> {
    positive("diameter", p.diameter)?;
    positive("plate_thickness", p.plate_thickness)?;
    positive("vane_height", p.vane_height)?;
    positive("vane_thickness", p.vane_thickness)?;
    positive("vane_inner_radius", p.vane_inner_radius)?;
    positive("shaft_radius", p.shaft_radius)?;
    require(
        p.shaft_length.is_finite() && p.shaft_length >= 0.0,
        "shaft_length",
        p.shaft_length,
        "must be finite and >= 0 (metres)",
    )?;
    segments("vanes", p.vanes, 1)?;
    segments("around_segments", p.around_segments, 8)?;
    let radius = p.radius();
    let half_t = p.vane_thickness / 2.0;
    let tip = (radius * radius - half_t * half_t).max(0.0).sqrt();
    require(
        p.vane_inner_radius < tip,
        "vane_inner_radius",
        p.vane_inner_radius,
        "must be smaller than diameter / 2, or there is no vane",
    )?;
    require(
        p.shaft_radius <= radius,
        "shaft_radius",
        p.shaft_radius,
        "must not exceed diameter / 2",
    )?;
    // the vanes must not overlap each other at their inner end
    let pitch = TAU * p.vane_inner_radius / p.vanes as f64;
    require(
        p.vane_thickness < pitch,
        "vanes",
        p.vanes as f64,
        "too many vanes for their thickness at vane_inner_radius (they would overlap): fewer vanes or a larger vane_inner_radius",
    )?;
    let (t, top) = (p.plate_thickness, p.plate_thickness + p.shaft_length);
    let mut profile = vec![(0.0, 0.0), (radius, 0.0), (radius, t)];
    if p.shaft_length > 0.0 {
        profile.push((p.shaft_radius, t));
        profile.push((p.shaft_radius, top));
    }
    profile.push((0.0, top));
    let mut mesh = lathe(&profile, p.around_segments);
    // a vane is an untwisted slab from −vane_height up into the plate (to half its
    // thickness), so it overlaps the plate and stays closed on its own
    let vane = BladeParams {
        diameter: p.diameter,
        blade_thickness: p.vane_thickness,
        axial_height: p.vane_height + t / 2.0,
        twist: 0.0,
        radial_segments: 1,
        axial_segments: 1,
        ..BladeParams::default()
    };
    for k in 0..p.vanes {
        let mut slab = twisted_slab(
            &vane,
            TAU * k as f64 / p.vanes as f64,
            p.vane_inner_radius,
            tip,
        );
        slab.translate(DVec3::new(0.0, 0.0, -p.vane_height));
        mesh.append(&slab);
    }
    Ok(mesh)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_head_is_closed_outward_and_sized() {
        let p = ShearHeadParams::default();
        let m = ft4_shear_head(&p).unwrap();
        assert!(m.validate().is_empty(), "{:?}", m.validate());
        assert!(m.is_watertight());
        let bb = m.bounding_box().unwrap();
        assert!((bb.min.z + p.vane_height).abs() < 1e-15);
        assert!((bb.max.z - p.plate_thickness - p.shaft_length).abs() < 1e-15);
        let rmax = m
            .vertices
            .iter()
            .map(|v| v.truncate().length())
            .fold(0.0, f64::max);
        assert!((rmax - p.radius()).abs() < 1e-12);
        // volume: the plate and shaft cylinders (faceted) plus the vanes below the plate
        // (the part inside the plate overlaps and counts twice in the signed volume)
        let n = p.around_segments as f64;
        let facet = 0.5 * n * (TAU / n).sin(); // polygon area / r²
        let plate = facet * p.radius().powi(2) * p.plate_thickness;
        let shaft = facet * p.shaft_radius.powi(2) * p.shaft_length;
        let tip = (p.radius().powi(2) - (p.vane_thickness / 2.0).powi(2)).sqrt();
        let vane = p.vane_thickness
            * (tip - p.vane_inner_radius)
            * (p.vane_height + p.plate_thickness / 2.0);
        let expected = plate + shaft + p.vanes as f64 * vane;
        let rel = (m.signed_volume() - expected).abs() / expected;
        assert!(rel < 1e-9, "volume off by {rel}");
    }

    #[test]
    fn a_point_between_the_vanes_is_outside_and_one_in_a_vane_inside() {
        let p = ShearHeadParams::default();
        let m = ft4_shear_head(&p).unwrap();
        let z = -p.vane_height / 2.0;
        // on vane 0's mid-plane (along +x), 8 mm out
        assert!((m.winding_number(DVec3::new(0.008, 0.0, z)) - 1.0).abs() < 1e-9);
        // half-way to the next vane (10° round)
        let a = TAU / p.vanes as f64 / 2.0;
        assert!(
            m.winding_number(DVec3::new(0.008 * a.cos(), 0.008 * a.sin(), z))
                .abs()
                < 1e-9
        );
        // below the vanes
        assert!(
            m.winding_number(DVec3::new(0.008, 0.0, -1.1 * p.vane_height))
                .abs()
                < 1e-9
        );
    }

    #[test]
    fn bad_parameters_are_errors() {
        let bad = |f: fn(&mut ShearHeadParams)| {
            let mut p = ShearHeadParams::default();
            f(&mut p);
            ft4_shear_head(&p).unwrap_err().to_string()
        };
        assert!(bad(|p| p.vane_height = 0.0).contains("vane_height"));
        assert!(bad(|p| p.vanes = 200).contains("vanes"));
        assert!(bad(|p| p.vane_inner_radius = 0.013).contains("vane_inner_radius"));
        assert!(bad(|p| p.shaft_length = f64::NAN).contains("shaft_length"));
    }
}
