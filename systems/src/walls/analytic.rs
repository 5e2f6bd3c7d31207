//! Analytic wall primitives (exact and cheap): a plane (optionally bounded to a disk) and
//! the inside of a finite cylinder. Geometry only; the contact law is the LSD's.

use crate::Vec3;
use serde::{Deserialize, Serialize};

/// An analytic wall surface, in world coordinates.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum AnalyticShape {
    /// The plane through `point` with unit `normal` pointing to the particle side.
    /// With `radius`, only the disk of that radius around `point` is solid.
    Plane {
        /// A point of the plane, m.
        point: Vec3,
        /// Unit normal towards the particles.
        normal: Vec3,
        /// Optional disk radius, m.
        #[serde(default)]
        radius: Option<f64>,
    },
    /// The inner surface of a cylinder: axis through `base` along unit `axis`, from
    /// `base` to `base + height·axis`; particles are inside.
    CylinderInside {
        /// Centre of the bottom circle, m.
        base: Vec3,
        /// Unit axis.
        axis: Vec3,
        /// Inner radius, m.
        radius: f64,
        /// Height along the axis, m.
        height: f64,
    },
}

/// Where a sphere centre stands relative to a wall surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfacePoint {
    /// Signed distance from the centre to the surface along `normal` (positive on the
    /// particle side), m.
    pub distance: f64,
    /// Unit normal from the sphere centre towards the wall (the contact normal `n`).
    pub normal: Vec3,
    /// Closest point on the surface, m.
    pub point: Vec3,
}

impl AnalyticShape {
    /// The surface point nearest to `c`, or `None` when `c` is outside the surface's extent
    /// (beyond a disk's rim, above or below a cylinder, on a cylinder's axis) or more than
    /// `max_depth` behind it.
    pub fn nearest(&self, c: Vec3, max_depth: f64) -> Option<SurfacePoint> {
        match *self {
            AnalyticShape::Plane {
                point,
                normal,
                radius,
            } => {
                let d = (c - point).dot(normal);
                if d < -max_depth {
                    return None;
                }
                let foot = c - d * normal;
                if let Some(r) = radius {
                    if (foot - point).length_squared() > r * r {
                        return None;
                    }
                }
                Some(SurfacePoint {
                    distance: d,
                    normal: -normal,
                    point: foot,
                })
            }
            AnalyticShape::CylinderInside {
                base,
                axis,
                radius,
                height,
            } => {
                let rel = c - base;
                let h = rel.dot(axis);
                if !(0.0..=height).contains(&h) {
                    return None;
                }
                let radial = rel - h * axis;
                let rho = radial.length();
                if rho < 1e-12 * radius.max(1e-300) {
                    return None;
                }
                let d = radius - rho;
                if d < -max_depth {
                    return None;
                }
                let n = radial / rho;
                Some(SurfacePoint {
                    distance: d,
                    normal: n,
                    point: base + h * axis + n * radius,
                })
            }
        }
    }

    /// The shape (given in a body frame) placed by the rigid motion `x → q x + t`.
    pub fn posed(&self, t: Vec3, q: glam::DQuat) -> AnalyticShape {
        match *self {
            AnalyticShape::Plane {
                point,
                normal,
                radius,
            } => AnalyticShape::Plane {
                point: q * point + t,
                normal: q * normal,
                radius,
            },
            AnalyticShape::CylinderInside {
                base,
                axis,
                radius,
                height,
            } => AnalyticShape::CylinderInside {
                base: q * base + t,
                axis: q * axis,
                radius,
                height,
            },
        }
    }

    /// How far the surface of `self` is from the surface of `other` (the same shape
    /// moved), m: finite when the motion keeps the surface's orientation (a plane moving
    /// along or turning about its normal, a cylinder moving along or turning about its
    /// axis), infinite otherwise.
    pub fn surface_shift(&self, other: &AnalyticShape) -> f64 {
        let same_dir = |a: Vec3, b: Vec3| (a - b).length() < 1e-12;
        match (*self, *other) {
            (
                AnalyticShape::Plane {
                    point: p,
                    normal: n,
                    ..
                },
                AnalyticShape::Plane {
                    point: q,
                    normal: m,
                    ..
                },
            ) if same_dir(n, m) => {
                let d = q - p;
                let along = d.dot(n);
                let across = (d - along * n).length();
                // a bounded disk also moves sideways
                along.abs() + across
            }
            (
                AnalyticShape::CylinderInside {
                    base: p, axis: u, ..
                },
                AnalyticShape::CylinderInside {
                    base: q, axis: w, ..
                },
            ) if same_dir(u, w) => (q - p).length(),
            _ => f64::INFINITY,
        }
    }

    /// Checks the shape's numbers; returns a description of the first problem.
    pub fn problem(&self) -> Option<String> {
        let unit = |v: Vec3| v.is_finite() && (v.length() - 1.0).abs() < 1e-9;
        match *self {
            AnalyticShape::Plane {
                point,
                normal,
                radius,
            } => {
                if !point.is_finite() {
                    return Some("plane point is not finite".into());
                }
                if !unit(normal) {
                    return Some(format!("plane normal {normal:?} must be a unit vector"));
                }
                if let Some(r) = radius {
                    if r.is_nan() || r <= 0.0 {
                        return Some("plane disk radius must be > 0".into());
                    }
                }
                None
            }
            AnalyticShape::CylinderInside {
                base,
                axis,
                radius,
                height,
            } => {
                if !base.is_finite() {
                    return Some("cylinder base is not finite".into());
                }
                if !unit(axis) {
                    return Some(format!("cylinder axis {axis:?} must be a unit vector"));
                }
                if radius.is_nan() || radius <= 0.0 || height.is_nan() || height <= 0.0 {
                    return Some("cylinder radius and height must be > 0".into());
                }
                None
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plane_distance_and_normal() {
        let p = AnalyticShape::Plane {
            point: Vec3::ZERO,
            normal: Vec3::Z,
            radius: None,
        };
        let s = p.nearest(Vec3::new(1.0, 2.0, 0.3), 1.0).unwrap();
        assert_eq!(s.distance, 0.3);
        assert_eq!(s.normal, -Vec3::Z);
        assert_eq!(s.point, Vec3::new(1.0, 2.0, 0.0));
        let disk = AnalyticShape::Plane {
            point: Vec3::ZERO,
            normal: Vec3::Z,
            radius: Some(0.5),
        };
        assert!(disk.nearest(Vec3::new(1.0, 0.0, 0.1), 1.0).is_none());
    }

    #[test]
    fn cylinder_inside_distance() {
        let c = AnalyticShape::CylinderInside {
            base: Vec3::ZERO,
            axis: Vec3::Z,
            radius: 0.0125,
            height: 0.072,
        };
        let s = c.nearest(Vec3::new(0.012, 0.0, 0.01), 1.0).unwrap();
        assert!((s.distance - 0.0005).abs() < 1e-15);
        assert_eq!(s.normal, Vec3::X);
        assert!(c.nearest(Vec3::new(0.012, 0.0, 0.08), 1.0).is_none());
    }
}
