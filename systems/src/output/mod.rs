//! Output writers (VTK XML, EnSight 6) and atomic file writing, as plain functions on slices,
//! and what a run needs to write them as it goes: owned frames captured from the world
//! ([`capture`]), viewing meshes of the analytic walls ([`tessellate`]), the series of an
//! output folder ([`series`]) and a writer thread ([`background`]).
//!
//! All inputs are SI (metres, m/s, rad/s, newtons); the writers do not convert units.

pub mod atomic;
pub mod background;
pub mod capture;
pub mod ensight;
mod error;
mod frame;
pub mod pvd;
pub mod series;
pub mod tessellate;
pub mod vtk;

pub use atomic::{write_atomic, write_atomic_with};
pub use background::BackgroundWriter;
pub use capture::{body_outlines, capture_frame, BodyOutline, OwnedFrame};
pub use ensight::EnsightSeries;
pub use error::OutputError;
pub use frame::{MeshFrame, ParticleFrame};
pub use pvd::{PvdEntry, PvdSeries};
pub use series::{remove_temporary_files, Formats, SeriesWriter};
pub use vtk::{write_mesh_vtp, write_particles_vtp, VtkEncoding};
