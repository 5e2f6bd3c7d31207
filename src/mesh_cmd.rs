//! `powdersim mesh`: writes the procedural FT4 blade or vessel as an STL file (in mm) so
//! it can be viewed, or replaced by a user's CAD file.

use crate::testers::ft4::geometry::{ft4_blade, ft4_vessel, BladeParams, VesselParams};
use powdersim_systems::geometry::mesh_io::{write_stl_ascii, write_stl_binary};
use powdersim_systems::geometry::{BoundingBox, TriangleMesh};
use std::path::PathBuf;

/// Millimetres per metre: the command line and the STL file are in mm.
const MM: f64 = 1000.0;

/// Which mesh to write (lengths in mm, angles in degrees; STL output in mm).
#[derive(clap::Subcommand, Clone, Debug)]
pub enum MeshCommand {
    /// The FT4 two-bladed twisted impeller (defaults: the 23.5 mm blade).
    Ft4Blade {
        /// Tip diameter, mm [default: 23.5].
        #[arg(long)]
        diameter: Option<f64>,
        /// Hub radius, mm [default: 3].
        #[arg(long)]
        hub_radius: Option<f64>,
        /// Blade thickness (tangential), mm [default: 1.5].
        #[arg(long)]
        blade_thickness: Option<f64>,
        /// Blade height along the axis, mm [default: 8].
        #[arg(long)]
        axial_height: Option<f64>,
        /// Twist of each blade from bottom to top, degrees [default: 90].
        #[arg(long)]
        twist_deg: Option<f64>,
        /// Shaft radius, mm [default: 3].
        #[arg(long)]
        shaft_radius: Option<f64>,
        /// Shaft length above the blade top, mm (0 = no shaft) [default: 75].
        #[arg(long)]
        shaft_length: Option<f64>,
        /// Subdivisions of a blade from root to tip [default: 8].
        #[arg(long)]
        radial_segments: Option<u32>,
        /// Subdivisions of a blade along its height [default: 16].
        #[arg(long)]
        axial_segments: Option<u32>,
        /// Facets around the hub and shaft (at least 8) [default: 48].
        #[arg(long)]
        around_segments: Option<u32>,
        /// Output file options.
        #[command(flatten)]
        out: MeshOut,
    },
    /// The FT4 vessel: base disk and cylindrical wall, open at the top (defaults: 25 mm × 72 mm).
    Ft4Vessel {
        /// Inner diameter, mm [default: 25].
        #[arg(long)]
        inner_diameter: Option<f64>,
        /// Wall height above the base, mm [default: 72].
        #[arg(long)]
        height: Option<f64>,
        /// Facets around the wall [default: 96].
        #[arg(long)]
        segments: Option<u32>,
        /// Output file options.
        #[command(flatten)]
        out: MeshOut,
    },
}

/// Where and how the STL is written.
#[derive(clap::Args, Clone, Debug)]
pub struct MeshOut {
    /// Output STL file (coordinates in mm, the usual STL unit).
    #[arg(long)]
    pub out: PathBuf,
    /// Write ASCII STL instead of binary.
    #[arg(long)]
    pub ascii: bool,
}

/// What was written.
#[derive(Clone, Debug)]
pub struct MeshReport {
    /// The file written.
    pub path: PathBuf,
    /// Number of triangles.
    pub triangles: usize,
    /// Bounding box, m.
    pub bounds: Option<BoundingBox>,
    /// Whether the mesh is closed and consistently wound.
    pub watertight: bool,
}

impl std::fmt::Display for MeshReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(f, "wrote {} (STL, mm)", self.path.display())?;
        writeln!(f, "triangles: {}", self.triangles)?;
        if let Some(b) = self.bounds {
            let (lo, hi, s) = (b.min * MM, b.max * MM, b.size() * MM);
            writeln!(
                f,
                "bounding box, mm: x {:.3} .. {:.3}, y {:.3} .. {:.3}, z {:.3} .. {:.3} (size {:.3} × {:.3} × {:.3})",
                lo.x, hi.x, lo.y, hi.y, lo.z, hi.z, s.x, s.y, s.z
            )?;
        }
        write!(
            f,
            "watertight: {}",
            if self.watertight {
                "yes"
            } else {
                "no (open surface)"
            }
        )
    }
}

/// `Some(mm)` as metres, else `default`.
fn m(v: Option<f64>, default: f64) -> f64 {
    v.map_or(default, |x| x / MM)
}

/// Builds the requested mesh (in metres) and its output options.
pub fn build(cmd: &MeshCommand) -> anyhow::Result<(TriangleMesh, &MeshOut)> {
    match cmd {
        MeshCommand::Ft4Blade {
            diameter,
            hub_radius,
            blade_thickness,
            axial_height,
            twist_deg,
            shaft_radius,
            shaft_length,
            radial_segments,
            axial_segments,
            around_segments,
            out,
        } => {
            let d = BladeParams::default();
            let p = BladeParams {
                diameter: m(*diameter, d.diameter),
                hub_radius: m(*hub_radius, d.hub_radius),
                blade_thickness: m(*blade_thickness, d.blade_thickness),
                axial_height: m(*axial_height, d.axial_height),
                twist: twist_deg.map_or(d.twist, f64::to_radians),
                shaft_radius: m(*shaft_radius, d.shaft_radius),
                shaft_length: m(*shaft_length, d.shaft_length),
                radial_segments: radial_segments.unwrap_or(d.radial_segments),
                axial_segments: axial_segments.unwrap_or(d.axial_segments),
                around_segments: around_segments.unwrap_or(d.around_segments),
            };
            let mesh = ft4_blade(&p).map_err(|e| {
                anyhow::anyhow!("mesh ft4-blade (lengths here in m; the options take mm): {e}")
            })?;
            Ok((mesh, out))
        }
        MeshCommand::Ft4Vessel {
            inner_diameter,
            height,
            segments,
            out,
        } => {
            let d = VesselParams::default();
            let p = VesselParams {
                inner_diameter: m(*inner_diameter, d.inner_diameter),
                height: m(*height, d.height),
                segments: segments.unwrap_or(d.segments),
            };
            let mesh = ft4_vessel(&p).map_err(|e| {
                anyhow::anyhow!("mesh ft4-vessel (lengths here in m; the options take mm): {e}")
            })?;
            Ok((mesh, out))
        }
    }
}

/// Builds the mesh, writes it in mm and reports what was written.
pub fn run(cmd: &MeshCommand) -> anyhow::Result<MeshReport> {
    let (mesh, out) = build(cmd)?;
    let written = if out.ascii {
        write_stl_ascii(&mesh, &out.out, MM)
    } else {
        write_stl_binary(&mesh, &out.out, MM)
    };
    written.map_err(|e| anyhow::anyhow!("{}: {e}", out.out.display()))?;
    Ok(MeshReport {
        path: out.out.clone(),
        triangles: mesh.triangles.len(),
        bounds: mesh.bounding_box(),
        watertight: mesh.is_watertight(),
    })
}
