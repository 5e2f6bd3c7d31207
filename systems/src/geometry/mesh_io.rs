//! Mesh files: STL (binary and ASCII, auto-detected) and OBJ readers, binary and ASCII STL
//! writers, and the [`MeshError`] they report.
//!
//! The readers are hand-written for hostile input: every problem is an error or a warning,
//! never a panic, and no allocation is larger than a small multiple of the input size (a
//! binary STL's claimed triangle count is checked against the file length before anything is
//! allocated). Coordinates are multiplied by `scale` on reading (0.001 for a file in mm) and
//! STL vertices with bit-identical coordinates are welded, so neighbouring facets share
//! vertex indices. Degenerate triangles are removed with a warning.

use std::collections::HashMap;
use std::io::Write;
use std::path::Path;

use glam::DVec3;

use super::mesh::{MeshIssue, TriangleMesh};

/// Everything that can go wrong reading, writing or building a mesh.
#[derive(Debug, thiserror::Error)]
pub enum MeshError {
    /// The file could not be read.
    #[error("cannot read mesh file {path}: {source}; check that the path exists and is readable")]
    Read {
        /// The file.
        path: String,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The file could not be written.
    #[error(
        "cannot write mesh file {path}: {source}; check that the directory exists and is writable"
    )]
    Write {
        /// The file.
        path: String,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The file name does not say which format it is.
    #[error("{path}: unknown mesh format (extension {extension:?}); use a .stl (binary or ASCII) or .obj file")]
    UnknownFormat {
        /// The file.
        path: String,
        /// The extension found.
        extension: String,
    },
    /// A binary STL whose length does not match its triangle count.
    #[error("{path}: binary STL header claims {claimed} triangles, which need {needed} bytes, but the file has {actual} bytes; the file is truncated or not an STL: re-export it")]
    StlSize {
        /// The file.
        path: String,
        /// Triangle count from the header.
        claimed: u32,
        /// Bytes that count needs (84 + 50 per triangle).
        needed: u64,
        /// Bytes in the file.
        actual: u64,
    },
    /// Too short to be a binary STL and not ASCII STL either.
    #[error("{path}: {actual} bytes is too short for a binary STL (84 bytes minimum) and the file does not start with \"solid\"; it is not an STL file: re-export it")]
    StlTooShort {
        /// The file.
        path: String,
        /// Bytes in the file.
        actual: u64,
    },
    /// A syntax error in a text format.
    #[error("{path}:{line}: {message}; {fix}")]
    Syntax {
        /// The file.
        path: String,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        message: String,
        /// How to fix it.
        fix: &'static str,
    },
    /// A NaN or infinite coordinate.
    #[error("{path}: {location}: a coordinate is NaN or infinite (after scaling); fix that facet in the source model and re-export, or check the scale")]
    NonFinite {
        /// The file.
        path: String,
        /// Where ("line 12", "triangle 7").
        location: String,
    },
    /// No (non-degenerate) triangles at all.
    #[error("{path}: contains no usable triangles{detail}; check that the export is a non-empty surface mesh")]
    Empty {
        /// The file.
        path: String,
        /// Extra detail (may be empty).
        detail: String,
    },
    /// A scale factor that is zero, negative, NaN or infinite.
    #[error("invalid scale {scale}: it must be finite and positive (e.g. 0.001 for a file in millimetres)")]
    InvalidScale {
        /// The rejected scale.
        scale: String,
    },
    /// A mesh that fails validation.
    #[error("invalid mesh: {details}; fix the mesh (NaN coordinates, bad indices, no triangles) before using it")]
    InvalidMesh {
        /// The issues found.
        details: String,
    },
    /// A bad procedural-geometry parameter.
    #[error("invalid parameter {name} = {value}: {requirement}")]
    InvalidParameter {
        /// Parameter name.
        name: &'static str,
        /// Rejected value (SI).
        value: f64,
        /// What it must satisfy.
        requirement: &'static str,
    },
}

impl MeshError {
    /// An [`MeshError::InvalidMesh`] listing (at most the first ten) issues.
    pub fn invalid_mesh(issues: &[MeshIssue]) -> Self {
        let mut details: Vec<String> = issues.iter().take(10).map(|i| i.to_string()).collect();
        if issues.len() > 10 {
            details.push(format!("and {} more", issues.len() - 10));
        }
        MeshError::InvalidMesh {
            details: details.join(", "),
        }
    }
}

/// A mesh read from a file, with the warnings about it (degenerate triangles removed, ...).
#[derive(Clone, Debug)]
pub struct LoadedMesh {
    /// The mesh, in metres.
    pub mesh: TriangleMesh,
    /// Human-readable warnings, each naming the file.
    pub warnings: Vec<String>,
}

fn check_scale(scale: f64) -> Result<(), MeshError> {
    if scale.is_finite() && scale > 0.0 {
        Ok(())
    } else {
        Err(MeshError::InvalidScale {
            scale: scale.to_string(),
        })
    }
}

fn read_bytes(path: &Path) -> Result<Vec<u8>, MeshError> {
    std::fs::read(path).map_err(|source| MeshError::Read {
        path: path.display().to_string(),
        source,
    })
}

/// Reads an STL or OBJ file chosen by its extension, scaling coordinates by `scale`.
pub fn read_mesh(path: impl AsRef<Path>, scale: f64) -> Result<LoadedMesh, MeshError> {
    let path = path.as_ref();
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    match ext.as_str() {
        "stl" => read_stl(path, scale),
        "obj" => read_obj(path, scale),
        _ => Err(MeshError::UnknownFormat {
            path: path.display().to_string(),
            extension: ext,
        }),
    }
}

/// Reads a binary or ASCII STL file, scaling coordinates by `scale`.
pub fn read_stl(path: impl AsRef<Path>, scale: f64) -> Result<LoadedMesh, MeshError> {
    let path = path.as_ref();
    check_scale(scale)?;
    parse_stl(&read_bytes(path)?, &path.display().to_string(), scale)
}

/// Reads a Wavefront OBJ file (v and f lines), scaling coordinates by `scale`.
pub fn read_obj(path: impl AsRef<Path>, scale: f64) -> Result<LoadedMesh, MeshError> {
    let path = path.as_ref();
    check_scale(scale)?;
    parse_obj(&read_bytes(path)?, &path.display().to_string(), scale)
}

/// Whether the bytes start (after white space) with the ASCII STL keyword "solid".
fn starts_with_solid(bytes: &[u8]) -> bool {
    let start = bytes
        .iter()
        .position(|b| !b.is_ascii_whitespace())
        .unwrap_or(bytes.len());
    bytes[start..]
        .get(..5)
        .is_some_and(|w| w.eq_ignore_ascii_case(b"solid"))
}

/// Whether the first 4 KiB hold a NUL byte or invalid UTF-8 (so the file is not text).
fn looks_binary(bytes: &[u8]) -> bool {
    let head = &bytes[..bytes.len().min(4096)];
    head.contains(&0) || std::str::from_utf8(head).is_err_and(|e| e.error_len().is_some())
}

/// Parses STL bytes (binary or ASCII, detected); `source` names the file in messages.
///
/// Detection: a file whose length is exactly 84 + 50·n for its header count n is binary
/// unless it starts with "solid" and parses completely as ASCII; a file starting with "solid"
/// is otherwise ASCII unless its start is not text; anything else is binary and its length
/// is checked against its count.
pub fn parse_stl(bytes: &[u8], source: &str, scale: f64) -> Result<LoadedMesh, MeshError> {
    check_scale(scale)?;
    let len = bytes.len() as u64;
    let claimed = bytes
        .get(80..84)
        .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]));
    let binary_sized = claimed.is_some_and(|n| 84 + 50 * n as u64 == len);
    if starts_with_solid(bytes) && !(claimed.is_some() && !binary_sized && looks_binary(bytes)) {
        match super::stl_ascii::parse(bytes, source, scale) {
            Ok(loaded) => Ok(loaded),
            Err(e) if binary_sized => {
                let mut loaded = parse_stl_binary(bytes, source, scale)?;
                loaded.warnings.insert(0, format!(
                    "{source}: starts with \"solid\" but is not valid ASCII STL ({e}); read as binary STL because its length matches the binary triangle count"
                ));
                Ok(loaded)
            }
            Err(e) => Err(e),
        }
    } else if claimed.is_some() {
        parse_stl_binary(bytes, source, scale)
    } else {
        Err(MeshError::StlTooShort {
            path: source.to_string(),
            actual: len,
        })
    }
}

/// Welds bit-identical vertices while building a mesh from corner triples.
#[derive(Default)]
pub(crate) struct Welder {
    map: HashMap<[u64; 3], u32>,
    /// The mesh being built.
    pub(crate) mesh: TriangleMesh,
}

impl Welder {
    /// Index of vertex `v` (added when new). `+ 0.0` folds -0.0 into 0.0.
    pub(crate) fn vertex(&mut self, v: DVec3) -> u32 {
        let key = [
            (v.x + 0.0).to_bits(),
            (v.y + 0.0).to_bits(),
            (v.z + 0.0).to_bits(),
        ];
        let vertices = &mut self.mesh.vertices;
        *self.map.entry(key).or_insert_with(|| {
            vertices.push(v);
            (vertices.len() - 1) as u32
        })
    }
}

/// Removes degenerate triangles, warns about them, and errors when nothing is left.
pub(crate) fn finish(
    mut mesh: TriangleMesh,
    source: &str,
    mut warnings: Vec<String>,
) -> Result<LoadedMesh, MeshError> {
    let total = mesh.triangles.len();
    let removed = mesh.clean();
    if removed > 0 {
        warnings.push(format!(
            "{source}: removed {removed} of {total} triangles with zero area (degenerate)"
        ));
    }
    if mesh.triangles.is_empty() {
        let detail = if total > 0 {
            format!(" (all {total} triangles are degenerate)")
        } else {
            String::new()
        };
        return Err(MeshError::Empty {
            path: source.to_string(),
            detail,
        });
    }
    Ok(LoadedMesh { mesh, warnings })
}

fn f32_at(bytes: &[u8], at: usize) -> f64 {
    f32::from_le_bytes([bytes[at], bytes[at + 1], bytes[at + 2], bytes[at + 3]]) as f64
}

/// Parses a binary STL; the claimed triangle count is checked against the length first.
pub fn parse_stl_binary(bytes: &[u8], source: &str, scale: f64) -> Result<LoadedMesh, MeshError> {
    check_scale(scale)?;
    let len = bytes.len() as u64;
    let Some(c) = bytes.get(80..84) else {
        return Err(MeshError::StlTooShort {
            path: source.to_string(),
            actual: len,
        });
    };
    let claimed = u32::from_le_bytes([c[0], c[1], c[2], c[3]]);
    let needed = 84 + 50 * claimed as u64;
    if len < needed {
        return Err(MeshError::StlSize {
            path: source.to_string(),
            claimed,
            needed,
            actual: len,
        });
    }
    let mut warnings = Vec::new();
    if len > needed {
        warnings.push(format!(
            "{source}: {} bytes after the {claimed} triangles the header announces were ignored",
            len - needed
        ));
    }
    let n = claimed as usize; // fits: n·50 <= file length
    let mut welder = Welder::default();
    welder.mesh.triangles.reserve(n);
    let mut disagreeing = 0usize;
    for t in 0..n {
        let rec = &bytes[84 + 50 * t..84 + 50 * t + 50];
        let normal = DVec3::new(f32_at(rec, 0), f32_at(rec, 4), f32_at(rec, 8));
        let mut corners = [DVec3::ZERO; 3];
        for (k, corner) in corners.iter_mut().enumerate() {
            let at = 12 + 12 * k;
            *corner = DVec3::new(f32_at(rec, at), f32_at(rec, at + 4), f32_at(rec, at + 8)) * scale;
            if !corner.is_finite() {
                return Err(MeshError::NonFinite {
                    path: source.to_string(),
                    location: format!("triangle {t} (0-based), vertex {k}"),
                });
            }
        }
        let winding = (corners[1] - corners[0]).cross(corners[2] - corners[0]);
        if normal.is_finite() && normal.dot(winding) < 0.0 {
            disagreeing += 1;
        }
        let tri = corners.map(|v| welder.vertex(v));
        welder.mesh.triangles.push(tri);
    }
    if disagreeing > 0 {
        warnings.push(format!(
            "{source}: {disagreeing} facets store a normal opposite to their vertex winding; the winding (right-hand rule) was used"
        ));
    }
    finish(welder.mesh, source, warnings)
}

/// Parses Wavefront OBJ bytes; `source` names the file in messages.
pub fn parse_obj(bytes: &[u8], source: &str, scale: f64) -> Result<LoadedMesh, MeshError> {
    super::obj::parse(bytes, source, scale)
}

fn invalid_for_writing(mesh: &TriangleMesh, scale: f64) -> Result<(), MeshError> {
    check_scale(scale)?;
    let errors = mesh.errors();
    if !errors.is_empty() {
        return Err(MeshError::invalid_mesh(&errors));
    }
    if u32::try_from(mesh.triangles.len()).is_err() {
        return Err(MeshError::InvalidMesh {
            details: "more than 4 294 967 295 triangles cannot be stored in a binary STL".into(),
        });
    }
    Ok(())
}

fn unit_normal(a: DVec3, b: DVec3, c: DVec3) -> DVec3 {
    (b - a).cross(c - a).try_normalize().unwrap_or(DVec3::ZERO)
}

/// Writes a binary STL to `out`, multiplying coordinates by `scale` (1000.0 writes mm).
pub fn write_stl_binary_to(
    mesh: &TriangleMesh,
    out: &mut impl Write,
    scale: f64,
) -> Result<(), std::io::Error> {
    let mut header = [0u8; 80];
    let text = b"binary STL written by powdersim";
    header[..text.len()].copy_from_slice(text);
    out.write_all(&header)?;
    out.write_all(&(mesh.triangles.len() as u32).to_le_bytes())?;
    for t in 0..mesh.triangles.len() {
        let [a, b, c] = mesh.corners(t).map(|v| v * scale);
        let mut rec = [0u8; 50];
        for (k, v) in [unit_normal(a, b, c), a, b, c].iter().enumerate() {
            for (j, x) in v.to_array().iter().enumerate() {
                let at = 12 * k + 4 * j;
                rec[at..at + 4].copy_from_slice(&(*x as f32).to_le_bytes());
            }
        }
        out.write_all(&rec)?;
    }
    Ok(())
}

/// Writes an ASCII STL to `out`, multiplying coordinates by `scale` (1000.0 writes mm).
pub fn write_stl_ascii_to(
    mesh: &TriangleMesh,
    out: &mut impl Write,
    scale: f64,
) -> Result<(), std::io::Error> {
    writeln!(out, "solid powdersim")?;
    for t in 0..mesh.triangles.len() {
        let [a, b, c] = mesh.corners(t).map(|v| v * scale);
        let n = unit_normal(a, b, c);
        writeln!(out, "  facet normal {:e} {:e} {:e}", n.x, n.y, n.z)?;
        writeln!(out, "    outer loop")?;
        for v in [a, b, c] {
            writeln!(out, "      vertex {:e} {:e} {:e}", v.x, v.y, v.z)?;
        }
        writeln!(out, "    endloop")?;
        writeln!(out, "  endfacet")?;
    }
    writeln!(out, "endsolid powdersim")
}

fn write_file(
    mesh: &TriangleMesh,
    path: &Path,
    scale: f64,
    write: fn(&TriangleMesh, &mut std::io::BufWriter<std::fs::File>, f64) -> std::io::Result<()>,
) -> Result<(), MeshError> {
    invalid_for_writing(mesh, scale)?;
    let err = |source| MeshError::Write {
        path: path.display().to_string(),
        source,
    };
    let mut out = std::io::BufWriter::new(std::fs::File::create(path).map_err(err)?);
    write(mesh, &mut out, scale).map_err(err)?;
    out.flush().map_err(err)
}

/// Writes `mesh` as a binary STL file, multiplying coordinates by `scale` (1000.0 writes mm).
pub fn write_stl_binary(
    mesh: &TriangleMesh,
    path: impl AsRef<Path>,
    scale: f64,
) -> Result<(), MeshError> {
    write_file(mesh, path.as_ref(), scale, write_stl_binary_to)
}

/// Writes `mesh` as an ASCII STL file, multiplying coordinates by `scale` (1000.0 writes mm).
pub fn write_stl_ascii(
    mesh: &TriangleMesh,
    path: impl AsRef<Path>,
    scale: f64,
) -> Result<(), MeshError> {
    write_file(mesh, path.as_ref(), scale, write_stl_ascii_to)
}
