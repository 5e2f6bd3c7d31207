//! VTK XML PolyData (`.vtp`) writers for particles and wall meshes, and a `.pvd` time series.
//!
//! Files use `header_type="UInt64"`, little-endian, and either appended raw
//! binary data (compact, the default for runs; ParaView reads it directly) or
//! inline ASCII (readable, handy for tests and debugging). Everything is written
//! atomically through [`write_atomic_with`](super::atomic::write_atomic_with).

use std::io::{self, Write};
use std::path::Path;

use glam::DVec3;

use super::atomic::write_atomic_with;
use super::{MeshFrame, OutputError, ParticleFrame};

pub use super::pvd::PvdSeries;

/// How the data arrays of a `.vtp` file are stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum VtkEncoding {
    /// Inline ASCII numbers (shortest round-trip decimal form).
    Ascii,
    /// One `<AppendedData encoding="raw">` block after the XML, little-endian binary.
    #[default]
    AppendedRaw,
}

/// One data array borrowed from the caller (or generated on the fly).
#[derive(Clone, Copy)]
enum Data<'a> {
    /// Scalars.
    F64(&'a [f64]),
    /// 3-vectors, written as 3 components.
    Vec3(&'a [DVec3]),
    /// Unsigned 32-bit integers.
    U32(&'a [u32]),
    /// Unsigned 64-bit integers.
    U64(&'a [u64]),
    /// The Int64 sequence `start + k·step` for `k = 1..=count`.
    Range { start: i64, step: i64, count: usize },
    /// Triangle connectivity, flattened to Int64.
    Tris(&'a [[u32; 3]]),
}

impl Data<'_> {
    /// VTK type name.
    fn vtk_type(&self) -> &'static str {
        match self {
            Data::F64(_) | Data::Vec3(_) => "Float64",
            Data::U32(_) => "UInt32",
            Data::U64(_) => "UInt64",
            Data::Range { .. } | Data::Tris(_) => "Int64",
        }
    }

    /// Components per tuple.
    fn components(&self) -> usize {
        if matches!(self, Data::Vec3(_)) {
            3
        } else {
            1
        }
    }

    /// Number of scalar values (tuples × components).
    fn values(&self) -> usize {
        match self {
            Data::F64(v) => v.len(),
            Data::Vec3(v) => 3 * v.len(),
            Data::U32(v) => v.len(),
            Data::U64(v) => v.len(),
            Data::Range { count, .. } => *count,
            Data::Tris(t) => 3 * t.len(),
        }
    }

    /// Size of the raw binary payload in bytes.
    fn byte_len(&self) -> usize {
        let width = if matches!(self, Data::U32(_)) { 4 } else { 8 };
        width * self.values()
    }

    /// Writes the values as little-endian binary.
    fn write_raw(&self, w: &mut dyn Write) -> io::Result<()> {
        match self {
            Data::F64(v) => v.iter().try_for_each(|x| w.write_all(&x.to_le_bytes())),
            Data::Vec3(v) => v.iter().try_for_each(|p| {
                p.to_array()
                    .iter()
                    .try_for_each(|x| w.write_all(&x.to_le_bytes()))
            }),
            Data::U32(v) => v.iter().try_for_each(|x| w.write_all(&x.to_le_bytes())),
            Data::U64(v) => v.iter().try_for_each(|x| w.write_all(&x.to_le_bytes())),
            Data::Range { start, step, count } => {
                (1..=*count as i64).try_for_each(|k| w.write_all(&(start + k * step).to_le_bytes()))
            }
            Data::Tris(t) => t
                .iter()
                .flatten()
                .try_for_each(|&i| w.write_all(&i64::from(i).to_le_bytes())),
        }
    }

    /// Writes the values as whitespace-separated ASCII, six per line.
    fn write_ascii(&self, w: &mut dyn Write) -> io::Result<()> {
        let mut k = 0usize;
        let mut put = |w: &mut dyn Write, s: std::fmt::Arguments| -> io::Result<()> {
            k += 1;
            let sep = if k.is_multiple_of(6) { "\n" } else { " " };
            write!(w, "{s}{sep}")
        };
        match self {
            Data::F64(v) => v.iter().try_for_each(|x| put(w, format_args!("{x:?}"))),
            Data::Vec3(v) => v
                .iter()
                .flat_map(|p| p.to_array())
                .try_for_each(|x| put(w, format_args!("{x:?}"))),
            Data::U32(v) => v.iter().try_for_each(|x| put(w, format_args!("{x}"))),
            Data::U64(v) => v.iter().try_for_each(|x| put(w, format_args!("{x}"))),
            Data::Range { start, step, count } => {
                (1..=*count as i64).try_for_each(|k| put(w, format_args!("{}", start + k * step)))
            }
            Data::Tris(t) => t
                .iter()
                .flatten()
                .try_for_each(|i| put(w, format_args!("{i}"))),
        }?;
        writeln!(w)
    }
}

/// A named array in one section of the file.
struct Array<'a> {
    /// `Name` attribute.
    name: &'static str,
    /// The values.
    data: Data<'a>,
}

/// The pieces of one PolyData file.
struct PolyData<'a> {
    /// Number of points.
    points: usize,
    /// Point coordinates.
    coords: &'a [DVec3],
    /// Per-point arrays.
    point_data: Vec<Array<'a>>,
    /// Cell section name: `Verts` or `Polys`.
    cell_kind: &'static str,
    /// Number of cells.
    cells: usize,
    /// Cell connectivity.
    connectivity: Data<'a>,
    /// Cell end offsets.
    offsets: Data<'a>,
}

impl PolyData<'_> {
    /// Writes the whole file.
    fn write(&self, w: &mut dyn Write, enc: VtkEncoding) -> io::Result<()> {
        writeln!(w, "<?xml version=\"1.0\"?>")?;
        writeln!(w, "<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">")?;
        writeln!(w, "  <PolyData>")?;
        let (verts, polys) = match self.cell_kind {
            "Verts" => (self.cells, 0),
            _ => (0, self.cells),
        };
        writeln!(w, "    <Piece NumberOfPoints=\"{}\" NumberOfVerts=\"{verts}\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"{polys}\">", self.points)?;
        let coords = Array {
            name: "Points",
            data: Data::Vec3(self.coords),
        };
        let conn = Array {
            name: "connectivity",
            data: self.connectivity,
        };
        let offs = Array {
            name: "offsets",
            data: self.offsets,
        };
        let mut offset = 0usize;
        let mut blocks: Vec<&Array> = Vec::new();
        if self.point_data.is_empty() {
            writeln!(w, "      <PointData>")?;
        } else {
            writeln!(
                w,
                "      <PointData Scalars=\"{}\">",
                self.point_data[0].name
            )?;
        }
        for a in &self.point_data {
            write_array_header(w, a, enc, &mut offset)?;
            blocks.push(a);
        }
        writeln!(w, "      </PointData>")?;
        writeln!(w, "      <Points>")?;
        write_array_header(w, &coords, enc, &mut offset)?;
        writeln!(w, "      </Points>")?;
        writeln!(w, "      <{}>", self.cell_kind)?;
        write_array_header(w, &conn, enc, &mut offset)?;
        write_array_header(w, &offs, enc, &mut offset)?;
        writeln!(w, "      </{}>", self.cell_kind)?;
        writeln!(w, "    </Piece>")?;
        writeln!(w, "  </PolyData>")?;
        if enc == VtkEncoding::AppendedRaw {
            blocks.extend([&coords, &conn, &offs]);
            write!(w, "  <AppendedData encoding=\"raw\">\n   _")?;
            for a in blocks {
                w.write_all(&(a.data.byte_len() as u64).to_le_bytes())?;
                a.data.write_raw(w)?;
            }
            writeln!(w, "\n  </AppendedData>")?;
        }
        writeln!(w, "</VTKFile>")
    }
}

/// Writes one `<DataArray>` element (inline data for ASCII, an offset for appended data).
fn write_array_header(
    w: &mut dyn Write,
    a: &Array,
    enc: VtkEncoding,
    offset: &mut usize,
) -> io::Result<()> {
    let head = format!(
        "        <DataArray type=\"{}\" Name=\"{}\" NumberOfComponents=\"{}\"",
        a.data.vtk_type(),
        a.name,
        a.data.components()
    );
    match enc {
        VtkEncoding::Ascii => {
            writeln!(w, "{head} format=\"ascii\">")?;
            a.data.write_ascii(w)?;
            writeln!(w, "        </DataArray>")
        }
        VtkEncoding::AppendedRaw => {
            writeln!(w, "{head} format=\"appended\" offset=\"{offset}\"/>")?;
            *offset += 8 + a.data.byte_len();
            Ok(())
        }
    }
}

/// Builds the PolyData description of a particle frame (one vertex cell per particle).
fn particle_polydata<'a>(frame: &ParticleFrame<'a>) -> Result<PolyData<'a>, OutputError> {
    let n = frame.validate("particle .vtp file")?;
    Ok(PolyData {
        points: n,
        coords: frame.positions,
        point_data: vec![
            Array {
                name: "radius",
                data: Data::F64(frame.radii),
            },
            Array {
                name: "velocity",
                data: Data::Vec3(frame.velocities),
            },
            Array {
                name: "angular_velocity",
                data: Data::Vec3(frame.angular_velocities),
            },
            Array {
                name: "normal_force",
                data: Data::F64(frame.normal_force),
            },
            Array {
                name: "material",
                data: Data::U32(frame.material),
            },
            Array {
                name: "group",
                data: Data::U32(frame.group),
            },
            Array {
                name: "id",
                data: Data::U64(frame.ids),
            },
        ],
        cell_kind: "Verts",
        cells: n,
        connectivity: Data::Range {
            start: -1,
            step: 1,
            count: n,
        },
        offsets: Data::Range {
            start: 0,
            step: 1,
            count: n,
        },
    })
}

/// Builds the PolyData description of a triangle mesh.
fn mesh_polydata<'a>(mesh: &MeshFrame<'a>) -> Result<PolyData<'a>, OutputError> {
    mesh.validate("mesh .vtp file")?;
    Ok(PolyData {
        points: mesh.vertices.len(),
        coords: mesh.vertices,
        point_data: Vec::new(),
        cell_kind: "Polys",
        cells: mesh.triangles.len(),
        connectivity: Data::Tris(mesh.triangles),
        offsets: Data::Range {
            start: 0,
            step: 3,
            count: mesh.triangles.len(),
        },
    })
}

/// The `.vtp` bytes of a particle frame: points with radius, velocity, angular_velocity,
/// normal_force, material, group and id point data, and one vertex cell per particle.
pub fn particles_vtp_bytes(
    frame: &ParticleFrame,
    enc: VtkEncoding,
) -> Result<Vec<u8>, OutputError> {
    let pd = particle_polydata(frame)?;
    let mut out = Vec::new();
    pd.write(&mut out, enc)
        .map_err(|e| OutputError::io(Path::new("<memory>"), e))?;
    Ok(out)
}

/// Writes a particle frame to `path` as `.vtp`, atomically.
pub fn write_particles_vtp(
    path: &Path,
    frame: &ParticleFrame,
    enc: VtkEncoding,
) -> Result<(), OutputError> {
    let pd = particle_polydata(frame)?;
    write_atomic_with(path, |w| pd.write(w, enc))
}

/// The `.vtp` bytes of a triangle mesh (world coordinates) as polygons.
pub fn mesh_vtp_bytes(mesh: &MeshFrame, enc: VtkEncoding) -> Result<Vec<u8>, OutputError> {
    let pd = mesh_polydata(mesh)?;
    let mut out = Vec::new();
    pd.write(&mut out, enc)
        .map_err(|e| OutputError::io(Path::new("<memory>"), e))?;
    Ok(out)
}

/// Writes a triangle mesh (world coordinates) to `path` as `.vtp` polygons, atomically.
pub fn write_mesh_vtp(path: &Path, mesh: &MeshFrame, enc: VtkEncoding) -> Result<(), OutputError> {
    let pd = mesh_polydata(mesh)?;
    write_atomic_with(path, |w| pd.write(w, enc))
}

#[cfg(test)]
#[path = "vtk_tests.rs"]
mod tests;
