//! Wavefront OBJ parser: `v` and `f` lines (faces fan-triangulated, `i`, `i/t`, `i//n`,
//! `i/t/n` references, negative indices relative to the vertices read so far); the other
//! OBJ statements (vn, vt, g, o, s, usemtl, ...) are ignored.

use super::mesh_io::{finish, LoadedMesh, MeshError};
use super::stl_ascii::{lines, parse_xyz, truncate};

const FIX: &str = "correct that line of the OBJ file or re-export it";

/// Statements that carry no surface geometry and are skipped silently.
const IGNORED: &[&str] = &[
    "vn",
    "vt",
    "vp",
    "g",
    "o",
    "s",
    "usemtl",
    "mtllib",
    "l",
    "p",
    "cstype",
    "deg",
    "bmat",
    "step",
    "curv",
    "curv2",
    "surf",
    "parm",
    "trim",
    "hole",
    "scrv",
    "sp",
    "end",
    "con",
    "mg",
    "bevel",
    "c_interp",
    "d_interp",
    "lod",
    "shadow_obj",
    "trace_obj",
    "ctech",
    "stech",
];

/// Parses OBJ bytes into a mesh scaled by `scale`.
pub(crate) fn parse(bytes: &[u8], source: &str, scale: f64) -> Result<LoadedMesh, MeshError> {
    if !(scale.is_finite() && scale > 0.0) {
        return Err(MeshError::InvalidScale {
            scale: scale.to_string(),
        });
    }
    let syntax = |line: usize, message: String| MeshError::Syntax {
        path: source.to_string(),
        line,
        message,
        fix: FIX,
    };
    let mut mesh = super::mesh::TriangleMesh::default();
    let mut face: Vec<u32> = Vec::new();
    // Largest positive index seen, with its line: checked once all vertices are known.
    let mut max_index: Option<(u64, usize)> = None;
    let mut unknown: Option<(usize, usize)> = None; // (count, first line)
    for item in lines(bytes, source, FIX) {
        let (line, text) = item?;
        let text = text.split('#').next().unwrap_or("");
        let mut tokens = text.split_whitespace();
        let Some(keyword) = tokens.next() else {
            continue;
        };
        match keyword {
            "v" => {
                if mesh.vertices.len() >= u32::MAX as usize {
                    return Err(syntax(line, "more than 2^32 - 1 vertices".into()));
                }
                mesh.vertices
                    .push(parse_xyz(&mut tokens, scale, source, line, FIX)?);
            }
            "f" => {
                face.clear();
                for token in tokens {
                    let index_text = token.split('/').next().unwrap_or("");
                    let index: i64 = index_text.parse().map_err(|_| {
                        syntax(
                            line,
                            format!("face reference {:?} is not an index", truncate(token)),
                        )
                    })?;
                    let n = mesh.vertices.len() as i64;
                    let resolved = match index {
                        0 => return Err(syntax(line, "vertex index 0 (OBJ counts from 1)".into())),
                        i if i < 0 => {
                            if -i > n {
                                return Err(syntax(
                                    line,
                                    format!("relative index {i} but only {n} vertices so far"),
                                ));
                            }
                            n + i
                        }
                        i => {
                            if i > u32::MAX as i64 {
                                return Err(syntax(line, format!("vertex index {i} is too large")));
                            }
                            if max_index.is_none_or(|(m, _)| (i as u64) > m) {
                                max_index = Some((i as u64, line));
                            }
                            i - 1
                        }
                    };
                    face.push(resolved as u32);
                }
                if face.len() < 3 {
                    return Err(syntax(
                        line,
                        format!("a face needs at least 3 vertices, found {}", face.len()),
                    ));
                }
                for k in 1..face.len() - 1 {
                    mesh.triangles.push([face[0], face[k], face[k + 1]]);
                }
            }
            k if IGNORED.contains(&k) => {}
            _ => {
                let (count, first) = unknown.unwrap_or((0, line));
                unknown = Some((count + 1, first));
            }
        }
    }
    if let Some((index, line)) = max_index {
        if index > mesh.vertices.len() as u64 {
            return Err(syntax(
                line,
                format!(
                    "vertex index {index} but the file has only {} vertices",
                    mesh.vertices.len()
                ),
            ));
        }
    }
    let mut warnings = Vec::new();
    if let Some((count, first)) = unknown {
        warnings.push(format!(
            "{source}: ignored {count} lines with unknown statements (the first at line {first})"
        ));
    }
    finish(mesh, source, warnings)
}
