//! Output writers (VTK XML, EnSight 6) and atomic file writing, as plain functions on slices.
//!
//! All inputs are SI (metres, m/s, rad/s, newtons); the writers do not convert units.

pub mod atomic;
pub mod ensight;
mod error;
mod frame;
pub mod pvd;
pub mod vtk;

pub use atomic::{write_atomic, write_atomic_with};
pub use ensight::EnsightSeries;
pub use error::OutputError;
pub use frame::{MeshFrame, ParticleFrame};
pub use pvd::{PvdEntry, PvdSeries};
pub use vtk::{write_mesh_vtp, write_particles_vtp, VtkEncoding};
