//! Sphere–wall queries shared by the candidate-list build and the contact pass: the
//! contacts of one sphere with one posed body, in world coordinates.

use super::PosedGeometry;
use crate::geometry::{ContactScratch, SurfaceContact};
use crate::Vec3;

/// Most contacts one particle keeps with one body (a concave corner of three faces).
pub const MAX_WALL_CONTACTS: usize = 4;

/// One contact of a sphere with a wall surface, world frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WallHit {
    /// Closest point on the surface, m.
    pub point: Vec3,
    /// Unit normal from the sphere centre towards the wall.
    pub normal: Vec3,
    /// Overlap (radius − distance); negative within the reach, m.
    pub overlap: f64,
}

/// Per-thread scratch of the mesh query.
#[derive(Default, Debug)]
pub struct WallScratch {
    mesh: ContactScratch,
    surface: Vec<SurfaceContact>,
}

/// Contacts (deepest first, at most [`MAX_WALL_CONTACTS`]) of the sphere `(centre, r)`
/// with `geometry` whose gap is below `reach`, written into `out`.
pub fn sphere_wall_hits(
    geometry: &PosedGeometry,
    centre: Vec3,
    r: f64,
    reach: f64,
    scratch: &mut WallScratch,
    out: &mut Vec<WallHit>,
) {
    out.clear();
    match geometry {
        PosedGeometry::Analytic(shape) => {
            // An analytic wall is a one-sided shell: a sphere whose centre is behind it
            // (a particle that went over a vessel's rim and falls down its outside) does
            // not touch it. Pushing such a sphere back through the shell would fire it
            // into the vessel with an overlap of more than its radius.
            if let Some(sp) = shape.nearest(centre, 0.0) {
                if sp.distance < r + reach {
                    out.push(WallHit {
                        point: sp.point,
                        normal: sp.normal,
                        overlap: r - sp.distance,
                    });
                }
            }
        }
        PosedGeometry::Mesh(mesh, pose) => {
            let local = pose.inverse_transform_point(centre);
            if mesh
                .sphere_contacts(
                    local,
                    r,
                    reach.max(0.0),
                    &mut scratch.mesh,
                    &mut scratch.surface,
                )
                .is_err()
            {
                return;
            }
            for c in scratch.surface.iter().take(MAX_WALL_CONTACTS) {
                out.push(WallHit {
                    point: pose.transform_point(c.point),
                    // the mesh's normal points from the surface to the centre
                    normal: -(pose.rotation * c.normal),
                    overlap: c.overlap,
                });
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::walls::analytic::AnalyticShape;

    fn vessel_hits(centre: Vec3, r: f64) -> Vec<WallHit> {
        let vessel = PosedGeometry::Analytic(AnalyticShape::CylinderInside {
            base: Vec3::ZERO,
            axis: Vec3::Z,
            radius: 0.0125,
            height: 0.02,
        });
        let mut out = Vec::new();
        sphere_wall_hits(
            &vessel,
            centre,
            r,
            0.0,
            &mut WallScratch::default(),
            &mut out,
        );
        out
    }

    #[test]
    fn a_sphere_outside_the_vessel_shell_does_not_touch_it() {
        let r = 1e-3;
        // inside, overlapping the shell by 0.2 mm: one contact, pushed inwards
        let inside = vessel_hits(Vec3::new(0.0125 - 0.8e-3, 0.0, 0.01), r);
        assert_eq!(inside.len(), 1);
        assert!((inside[0].overlap - 0.2e-3).abs() < 1e-12);
        assert!(inside[0].normal.x > 0.99);
        // outside (it went over the rim), its centre 0.5 mm behind the shell: no contact
        assert!(vessel_hits(Vec3::new(0.0125 + 0.5e-3, 0.0, 0.01), r).is_empty());
    }
}
