//! powdersim-systems: the DEM engine.
//!
//! Components, resources, the `Step` schedule's system sets, the pure physics
//! (contact laws, integrators, geometry kernels) and the systems that apply them.
//! Everything is SI inside (metres, seconds, kilograms, newtons).

pub mod bed;
pub mod checks;
pub mod components;
pub mod contact;
pub mod fill;
pub mod forces;
pub mod geometry;
pub mod integrate;
pub mod material;
pub mod neighbour;
pub mod output;
pub mod resources;
pub mod restart;
#[cfg(test)]
mod restart_tests;
pub mod sets;
pub mod settle;
pub mod stats;
pub mod store;
pub mod timing;
pub mod walls;

/// Double-precision 3-vector used for every position, velocity and force.
pub type Vec3 = glam::DVec3;

/// Double-precision rotation quaternion used for body poses.
pub type Quat = glam::DQuat;
