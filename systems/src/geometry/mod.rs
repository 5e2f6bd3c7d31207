//! Wall geometry: triangle meshes, mesh files, particle–triangle contact (testers' own
//! geometry, such as the FT4's vessel and blade, lives with the tester).
//!
//! - [`mesh`]: [`TriangleMesh`] (validation, cleaning, transforms, area/volume, parry `TriMesh`).
//! - [`mesh_io`]: STL (binary/ASCII) and OBJ readers, STL writers, [`MeshError`].
//! - [`tri_contact`]: sphere–mesh contacts with edge/vertex de-duplication ([`ContactMesh`]).
//!
//! Everything here is plain Rust on SI values (metres); no ECS.

pub mod mesh;
pub mod mesh_io;
mod obj;
mod stl_ascii;
pub mod tri_contact;

#[cfg(test)]
mod mesh_io_tests;
#[cfg(test)]
mod tri_contact_tests;

pub use mesh::{BoundingBox, MeshIssue, Severity, TriangleMesh};
pub use mesh_io::{read_mesh, read_obj, read_stl, LoadedMesh, MeshError};
pub use tri_contact::{ContactMesh, ContactOptions, ContactScratch, Feature, SurfaceContact};
