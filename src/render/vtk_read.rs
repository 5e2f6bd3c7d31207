//! Reading back the VTK files powdersim writes: `.pvd` collections and `.vtp` PolyData
//! with appended raw (the run's encoding) or inline ASCII arrays. It is not a general
//! VTK reader: other producers' files (compressed, base64, other header types) are
//! refused with an error that says so.

use anyhow::{anyhow, bail, Context, Result};
use powdersim_systems::Vec3 as DVec3;
use std::collections::BTreeMap;
use std::path::Path;

/// One `<DataSet>` of a `.pvd`: time (s) and file (relative to the `.pvd`).
pub type PvdEntry = (f64, String);

/// The datasets of a `.pvd` collection in file order.
pub fn read_pvd(path: &Path) -> Result<Vec<PvdEntry>> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("{}: cannot read the .pvd collection", path.display()))?;
    let mut out = Vec::new();
    for tag in tags(&text, "DataSet") {
        let time = attr(tag, "timestep")
            .and_then(|t| t.parse::<f64>().ok())
            .ok_or_else(|| anyhow!("{}: a DataSet has no numeric timestep", path.display()))?;
        let file = attr(tag, "file")
            .ok_or_else(|| anyhow!("{}: a DataSet has no file", path.display()))?;
        out.push((time, file.to_string()));
    }
    Ok(out)
}

/// The points, point arrays and cells of one `.vtp` file.
#[derive(Clone, Debug, Default)]
pub struct PolyData {
    /// Point coordinates.
    pub points: Vec<DVec3>,
    /// Point arrays by name: (components, values).
    pub point_data: BTreeMap<String, (usize, Vec<f64>)>,
    /// Polygon connectivity (point indices).
    pub connectivity: Vec<usize>,
    /// Polygon end offsets into `connectivity`.
    pub offsets: Vec<usize>,
}

impl PolyData {
    /// The scalar point array `name`, one value per point.
    pub fn scalars(&self, name: &str) -> Option<&[f64]> {
        self.point_data
            .get(name)
            .filter(|(c, v)| *c == 1 && v.len() == self.points.len())
            .map(|(_, v)| v.as_slice())
    }

    /// The 3-vector point array `name`, one vector per point.
    pub fn vectors(&self, name: &str) -> Option<Vec<DVec3>> {
        self.point_data
            .get(name)
            .filter(|(c, v)| *c == 3 && v.len() == 3 * self.points.len())
            .map(|(_, v)| {
                v.chunks_exact(3)
                    .map(|c| DVec3::new(c[0], c[1], c[2]))
                    .collect()
            })
    }

    /// The triangles (polygons with three points) as point indices.
    pub fn triangles(&self) -> Vec<[usize; 3]> {
        let mut start = 0;
        let mut out = Vec::new();
        for &end in &self.offsets {
            if end == start + 3 && end <= self.connectivity.len() {
                let c = &self.connectivity[start..end];
                if c.iter().all(|&i| i < self.points.len()) {
                    out.push([c[0], c[1], c[2]]);
                }
            }
            start = end;
        }
        out
    }
}

/// Reads a `.vtp` file written by powdersim.
pub fn read_vtp(path: &Path) -> Result<PolyData> {
    let bytes = std::fs::read(path)
        .with_context(|| format!("{}: cannot read the .vtp file", path.display()))?;
    parse_vtp(&bytes)
        .with_context(|| format!("{}: not a .vtp file powdersim can read", path.display()))
}

/// Parses the bytes of a `.vtp` file (see the module doc for what is supported).
pub fn parse_vtp(bytes: &[u8]) -> Result<PolyData> {
    let split = find(bytes, b"<AppendedData").unwrap_or(bytes.len());
    let head = std::str::from_utf8(&bytes[..split]).context("the XML part is not UTF-8")?;
    if !head.contains("type=\"PolyData\"") {
        bail!("not a VTK PolyData file");
    }
    if head.contains("compressor=")
        || (split < bytes.len() && !head.contains("header_type=\"UInt64\""))
    {
        bail!("compressed data or a header type other than UInt64 is not supported");
    }
    let appended = match find(&bytes[split..], b"_") {
        Some(i) if split < bytes.len() => &bytes[split + i + 1..],
        _ => &[][..],
    };
    let mut pd = PolyData::default();
    let mut section = "";
    let mut rest = head;
    while let Some(i) = rest.find('<') {
        rest = &rest[i + 1..];
        let end = rest
            .find('>')
            .ok_or_else(|| anyhow!("an XML tag is not closed"))?;
        let tag = &rest[..end];
        let name = tag.split_whitespace().next().unwrap_or("");
        if ["PointData", "Points", "Polys", "Verts", "CellData"].contains(&name) {
            section = name;
        }
        if name != "DataArray" {
            continue;
        }
        let body = &rest[end + 1..];
        let values = array_values(tag, body, appended)?;
        let comps: usize = attr(tag, "NumberOfComponents").unwrap_or("1").parse()?;
        let array = attr(tag, "Name").unwrap_or("");
        match (section, array) {
            ("Points", _) => {
                pd.points = values
                    .chunks_exact(3)
                    .map(|c| DVec3::new(c[0], c[1], c[2]))
                    .collect()
            }
            ("Polys", "connectivity") => pd.connectivity = to_indices(&values)?,
            ("Polys", "offsets") => pd.offsets = to_indices(&values)?,
            ("PointData", name) => {
                pd.point_data.insert(name.to_string(), (comps, values));
            }
            _ => {}
        }
    }
    Ok(pd)
}

/// The values of one `<DataArray>` (its tag `tag`, the text after it `body`).
fn array_values(tag: &str, body: &str, appended: &[u8]) -> Result<Vec<f64>> {
    let ty = attr(tag, "type").unwrap_or("");
    let width = match ty {
        "Float64" | "Int64" | "UInt64" => 8,
        "Float32" | "Int32" | "UInt32" => 4,
        _ => bail!("DataArray type '{ty}' is not supported"),
    };
    match attr(tag, "format") {
        Some("ascii") => {
            let text = &body[..body
                .find("</DataArray>")
                .ok_or_else(|| anyhow!("a DataArray is not closed"))?];
            text.split_whitespace()
                .map(|t| {
                    t.parse::<f64>()
                        .map_err(|e| anyhow!("ASCII value '{t}': {e}"))
                })
                .collect()
        }
        Some("appended") => {
            let offset: usize = attr(tag, "offset").unwrap_or("0").parse()?;
            let len_bytes = appended.get(offset..offset + 8).ok_or_else(|| {
                anyhow!("appended data offset {offset} is past the end of the file")
            })?;
            let len = u64::from_le_bytes(len_bytes.try_into()?) as usize;
            let data = appended.get(offset + 8..offset + 8 + len).ok_or_else(|| {
                anyhow!("appended block at {offset} is cut short (a half-written file?)")
            })?;
            Ok(data.chunks_exact(width).map(|c| decode(ty, c)).collect())
        }
        f => bail!("DataArray format {f:?} is not supported (ascii or appended raw only)"),
    }
}

/// One little-endian value of type `ty` as f64.
fn decode(ty: &str, c: &[u8]) -> f64 {
    let b8 = |c: &[u8]| <[u8; 8]>::try_from(c).unwrap_or([0; 8]);
    let b4 = |c: &[u8]| <[u8; 4]>::try_from(c).unwrap_or([0; 4]);
    match ty {
        "Float64" => f64::from_le_bytes(b8(c)),
        "Int64" => i64::from_le_bytes(b8(c)) as f64,
        "UInt64" => u64::from_le_bytes(b8(c)) as f64,
        "Float32" => f64::from(f32::from_le_bytes(b4(c))),
        "Int32" => f64::from(i32::from_le_bytes(b4(c))),
        _ => f64::from(u32::from_le_bytes(b4(c))),
    }
}

/// Non-negative integral values as indices.
fn to_indices(v: &[f64]) -> Result<Vec<usize>> {
    v.iter()
        .map(|&x| {
            if x >= 0.0 && x.fract() == 0.0 {
                Ok(x as usize)
            } else {
                Err(anyhow!("cell index {x} is not a non-negative integer"))
            }
        })
        .collect()
}

/// The inside of every `<name ...>` tag of `text`.
fn tags<'a>(text: &'a str, name: &str) -> Vec<&'a str> {
    let open = format!("<{name} ");
    let mut out = Vec::new();
    let mut rest = text;
    while let Some(i) = rest.find(&open) {
        rest = &rest[i + 1..];
        let end = rest.find('>').unwrap_or(rest.len());
        out.push(&rest[..end]);
    }
    out
}

/// The value of attribute `key` in a tag's text.
fn attr<'a>(tag: &'a str, key: &str) -> Option<&'a str> {
    let pat = format!(" {key}=\"");
    let i = tag.find(&pat)? + pat.len();
    let len = tag[i..].find('"')?;
    Some(&tag[i..i + len])
}

/// First position of `needle` in `hay`.
fn find(hay: &[u8], needle: &[u8]) -> Option<usize> {
    hay.windows(needle.len()).position(|w| w == needle)
}

#[cfg(test)]
mod tests {
    use super::*;
    use powdersim_systems::output::vtk::{mesh_vtp_bytes, particles_vtp_bytes};
    use powdersim_systems::output::{MeshFrame, ParticleFrame, VtkEncoding};

    fn frame_bytes(enc: VtkEncoding) -> Vec<u8> {
        let x = [DVec3::new(1.0, 2.0, 3.0), DVec3::new(-0.5, 0.25, 1e-3)];
        let v = [DVec3::new(0.1, 0.2, 0.3), DVec3::new(-1.0, 0.0, 2.5)];
        let f = ParticleFrame {
            positions: &x,
            radii: &[1e-3, 1.5e-3],
            velocities: &v,
            angular_velocities: &[DVec3::ZERO; 2],
            normal_force: &[0.0, 2.0],
            material: &[0, 1],
            group: &[3, 4],
            ids: &[7, 8],
        };
        particles_vtp_bytes(&f, enc).unwrap()
    }

    #[test]
    fn particle_files_read_back_in_both_encodings() {
        for enc in [VtkEncoding::AppendedRaw, VtkEncoding::Ascii] {
            let pd = parse_vtp(&frame_bytes(enc)).unwrap();
            assert_eq!(pd.points[1], DVec3::new(-0.5, 0.25, 1e-3), "{enc:?}");
            assert_eq!(pd.scalars("radius").unwrap(), &[1e-3, 1.5e-3]);
            assert_eq!(
                pd.vectors("velocity").unwrap()[1],
                DVec3::new(-1.0, 0.0, 2.5)
            );
            assert_eq!(pd.scalars("id").unwrap(), &[7.0, 8.0]);
        }
    }

    #[test]
    fn mesh_triangles_read_back_and_a_cut_file_is_an_error() {
        let v = [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z];
        let m = MeshFrame {
            name: "m",
            vertices: &v,
            triangles: &[[0, 1, 2], [0, 2, 3]],
        };
        let bytes = mesh_vtp_bytes(&m, VtkEncoding::AppendedRaw).unwrap();
        let pd = parse_vtp(&bytes).unwrap();
        assert_eq!(pd.triangles(), vec![[0, 1, 2], [0, 2, 3]]);
        let cut = &bytes[..bytes.len() - 40];
        assert!(parse_vtp(cut).is_err());
    }

    #[test]
    fn pvd_entries_are_parsed() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.pvd");
        let text = powdersim_systems::output::pvd::pvd_text(&[
            powdersim_systems::output::PvdEntry {
                time: 0.0,
                part: 0,
                file: "a_0.vtp".into(),
            },
            powdersim_systems::output::PvdEntry {
                time: 0.05,
                part: 0,
                file: "a_1.vtp".into(),
            },
        ]);
        std::fs::write(&p, text).unwrap();
        assert_eq!(
            read_pvd(&p).unwrap(),
            vec![(0.0, "a_0.vtp".to_string()), (0.05, "a_1.vtp".to_string())]
        );
    }
}
