//! powdersim-systems: the DEM engine.
//!
//! Components, resources, the `Step` schedule's system sets, the pure physics
//! (contact laws, integrators, geometry kernels) and the systems that apply them.
//! Everything is SI inside (metres, seconds, kilograms, newtons).

pub mod ft4;
pub mod geometry;
pub mod output;

/// Double-precision 3-vector used for every position, velocity and force.
pub type Vec3 = glam::DVec3;
