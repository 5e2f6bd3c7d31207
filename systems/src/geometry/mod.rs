//! Wall geometry: triangle meshes, mesh files, procedural tester geometry, particle–triangle contact.
//!
//! - [`mesh`]: [`TriangleMesh`] (validation, cleaning, transforms, area/volume, parry `TriMesh`).
//! - [`mesh_io`]: STL (binary/ASCII) and OBJ readers, STL writers, [`MeshError`].
//! - [`ft4`]: procedural FT4 vessel and twisted two-bladed impeller.
//! - [`tri_contact`]: sphere–mesh contacts with edge/vertex de-duplication ([`ContactMesh`]).
//!
//! Everything here is plain Rust on SI values (metres); no ECS.

pub mod ft4;
pub mod mesh;
pub mod mesh_io;
mod obj;
mod stl_ascii;
pub mod tri_contact;

#[cfg(test)]
mod mesh_io_tests;
#[cfg(test)]
mod tri_contact_tests;

pub use ft4::{ft4_blade, ft4_vessel, BladeParams, VesselParams};
pub use mesh::{BoundingBox, MeshIssue, Severity, TriangleMesh};
pub use mesh_io::{read_mesh, read_obj, read_stl, LoadedMesh, MeshError};
pub use tri_contact::{ContactMesh, ContactOptions, ContactScratch, Feature, SurfaceContact};
