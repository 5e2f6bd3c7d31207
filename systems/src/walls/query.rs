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
            if let Some(sp) = shape.nearest(centre, 2.0 * r) {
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
