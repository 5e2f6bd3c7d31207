//! Import of GFX input files (`Material.in`, `Control.in`, thesis appendix A) into a
//! powdersim [`Scenario`].
//!
//! GFX takes walls and the bounding box from its `Geometry.in`, which is not read: the
//! scenario gets the FT4 defaults (floor plane at z = 0 and a 25 mm × 72 mm vessel wall).
//! Everything GFX can do that powdersim cannot is listed in [`GfxImport::unsupported`].

mod control;
mod lines;
mod material;

pub use control::{parse_control_in, ControlFile, GfxGroup};
pub use lines::{classify, DataLine, Token};
pub use material::{parse_material_in, GfxMaterial, MaterialFile};

use crate::scenario::{
    DomainSpec, DtSpec, FillSpec, NeighbourSpec, OutputSpec, ParticleSource, PhysicsSpec, Scenario,
    TimeSpec, WallSpec,
};
use powdersim_systems::fill::{place, FillRegion, RadiusDistribution};
use powdersim_systems::neighbour::RebuildRule;
use powdersim_systems::resources::Integrator;
use powdersim_systems::walls::analytic::AnalyticShape;
use powdersim_systems::Vec3;
use std::path::Path;

/// The thesis's appendix A.1 `Control.in`, used when no `Control.in` is given.
pub const APPENDIX_CONTROL_IN: &str = include_str!("../scenarios/gfx/Control.in");

/// FT4 vessel inner radius, m (25 mm bore).
pub const FT4_VESSEL_RADIUS: f64 = 0.0125;
/// FT4 vessel wall height, m.
pub const FT4_VESSEL_HEIGHT: f64 = 0.072;

/// A GFX file that could not be read: the file, the 1-based line and what was expected.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{file}:{line}: {message}")]
pub struct GfxError {
    /// The file, as given.
    pub file: String,
    /// 1-based line number (the last line when the file ends early; 0 when unreadable).
    pub line: usize,
    /// What was wrong and how to fix it.
    pub message: String,
}

/// The result of an import.
#[derive(Clone, Debug, PartialEq)]
pub struct GfxImport {
    /// The scenario.
    pub scenario: Scenario,
    /// GFX settings powdersim does not apply, one sentence each (`file:line: ...`).
    pub unsupported: Vec<String>,
    /// Values changed or assumed on the way in, one sentence each.
    pub warnings: Vec<String>,
    /// Notes on where values came from (defaults for what GFX reads elsewhere).
    pub notes: Vec<String>,
}

impl GfxImport {
    /// The scenario as RON with every note, unsupported setting and warning as a `//`
    /// comment at the top.
    pub fn to_ron(&self) -> String {
        let mut out = String::from("// Imported from GFX input files by `powdersim import-gfx`.\n");
        let mut section = |title: &str, items: &[String]| {
            if !items.is_empty() {
                out.push_str(&format!("//\n// {title}:\n"));
                for i in items {
                    out.push_str(&format!("//   - {}\n", i.replace('\n', " ")));
                }
            }
        };
        section("Notes", &self.notes);
        section("Unsupported GFX settings (not applied)", &self.unsupported);
        section("Warnings", &self.warnings);
        let body = ron::ser::to_string_pretty(&self.scenario, ron::ser::PrettyConfig::default())
            .expect("a Scenario always serialises to RON");
        out.push_str(&body);
        out.push('\n');
        out
    }
}

fn read(path: &Path) -> Result<String, GfxError> {
    std::fs::read_to_string(path).map_err(|e| GfxError {
        file: path.display().to_string(),
        line: 0,
        message: format!("cannot read the file: {e} (check the path)"),
    })
}

/// Reads `Material.in` and, optionally, `Control.in` (default: the appendix A.1 values).
pub fn import_files(material: &Path, control: Option<&Path>) -> Result<GfxImport, GfxError> {
    let mtext = read(material)?;
    let ctext = control.map(read).transpose()?;
    let cname = control.map(|p| p.display().to_string());
    import(
        &mtext,
        &material.display().to_string(),
        ctext.as_deref().zip(cname.as_deref()),
    )
}

/// Imports from file contents: `material` text and its name, optional (`Control.in`
/// text, name).
pub fn import(
    material_text: &str,
    material_name: &str,
    control: Option<(&str, &str)>,
) -> Result<GfxImport, GfxError> {
    let m = parse_material_in(material_text, material_name)?;
    let mut notes = Vec::new();
    let (ctext, cname) = control.unwrap_or_else(|| {
        notes.push(
            "no Control.in given: the thesis's appendix A.1 Control.in values are used".into(),
        );
        (APPENDIX_CONTROL_IN, "Control.in (appendix A.1)")
    });
    let c = parse_control_in(ctext, cname)?;
    let mut warnings = m.warnings.clone();
    warnings.extend(c.warnings.iter().cloned());
    let mut unsupported = c.unsupported.clone();
    for mat in &m.materials {
        if mat.bond.iter().any(|&b| b != 0.0) {
            unsupported.push(format!(
                "{material_name}:{}: bond parameters of [{}] (ks_bond kd_bond sigb_0 sbn_max = {:?}): unsupported (no bond plugin)",
                mat.line, mat.name, mat.bond
            ));
        }
    }
    let fill = fill_spec(&m, &c, cname, &mut warnings, &mut unsupported)?;
    let wall_material = wall_material(&m, &fill.material);
    notes.push(format!(
        "walls: GFX reads them from Geometry.in, which is not imported; these are the FT4 defaults (floor plane at z = 0, vessel wall of radius {} mm and height {} mm, material [{wall_material}]); the blade is not a wall here (make one with `powdersim mesh ft4-blade`)",
        FT4_VESSEL_RADIUS * 1e3,
        FT4_VESSEL_HEIGHT * 1e3
    ));
    let walls = ft4_walls(&wall_material);
    let domain = domain(&c, &fill, cname, &mut notes, &mut warnings)?;
    let dt = if c.dt > 0.0 {
        DtSpec::Fixed(c.dt)
    } else {
        warnings.push(format!("{cname}: initial timestep {} < 0 (GFX calculates it): dt = shortest collision time / 50", c.dt));
        DtSpec::CollisionFraction(50.0)
    };
    let rebuild = match c.neighbour_update {
        0 => {
            warnings.push(format!(
                "{cname}: neighbour update interval 0: using the displacement rule"
            ));
            RebuildRule::Displacement
        }
        n => {
            if n < 0 {
                notes.push(format!("neighbour.rebuild: GFX's {n} means `calculate`; powdersim rebuilds every {} steps (use Displacement for the exact, never-missing rule)", -n));
            }
            RebuildRule::Every(n.unsigned_abs().min(u32::MAX as u64) as u32)
        }
    };
    if c.integration != 1 {
        warnings.push(format!(
            "{cname}: time integration scheme {}: only 1 (first order, GFX) is known; using Gfx",
            c.integration
        ));
    }
    let scenario = Scenario {
        name: "gfx-import".into(),
        description: format!("Imported from GFX {material_name} and {cname}."),
        seed: 0,
        materials: m
            .materials
            .iter()
            .map(|x| (x.name.clone(), x.props.clone()))
            .collect(),
        pairs: Vec::new(),
        physics: PhysicsSpec {
            gravity: Some(Vec3::from_array(c.gravity)),
            spin: c.spin,
            integrator: Integrator::Gfx,
            clamp_normal_tension: false,
        },
        time: TimeSpec {
            duration: c.duration,
            dt,
        },
        neighbour: NeighbourSpec {
            rebuild,
            ..NeighbourSpec::default()
        },
        domain,
        walls,
        particles: ParticleSource::Fill(fill),
        output: OutputSpec {
            log_interval: c.log_interval,
            restart_interval: (c.restart_interval > 0.0).then_some(c.restart_interval),
        },
    };
    Ok(GfxImport {
        scenario,
        unsupported,
        warnings,
        notes,
    })
}

/// The fill from the particle creation settings and group 1.
fn fill_spec(
    m: &MaterialFile,
    c: &ControlFile,
    cname: &str,
    warnings: &mut Vec<String>,
    unsupported: &mut Vec<String>,
) -> Result<FillSpec, GfxError> {
    let g = &c.groups[0];
    let err = |line: usize, message: String| GfxError {
        file: cname.into(),
        line,
        message,
    };
    let Some(mat) = m.materials.iter().find(|x| x.index as i64 == g.material) else {
        let known: Vec<String> = m
            .materials
            .iter()
            .map(|x| format!("{} [{}]", x.index, x.name))
            .collect();
        return Err(err(
            g.material_line,
            format!(
                "group 1 uses material {}, which Material.in does not define (defined: {})",
                g.material,
                known.join(", ")
            ),
        ));
    };
    if c.max_particles < 1 {
        return Err(err(
            c.max_particles_line,
            format!(
                "the maximum number of particles created is {}; it must be at least 1",
                c.max_particles
            ),
        ));
    }
    if c.particle_init != 2 {
        warnings.push(format!("{cname}: particle initialization {} reads Particle.in, which is not imported: the {} particles are created by a fill instead", c.particle_init, c.max_particles));
    }
    if c.groups.len() > 1 {
        unsupported.push(format!(
            "{cname}: particle groups 2..{}: unsupported (one fill group; only group 1 is used)",
            c.groups.len()
        ));
    }
    if g.size_distribution != 1 {
        warnings.push(format!("{cname}: group 1 size distribution {} (Rosin–Rammler): unsupported, radii are uniform in the range", g.size_distribution));
    }
    if g.kind != 1 {
        warnings.push(format!(
            "{cname}: group 1 particle type {}: only solid spheres (1) exist; spheres are used",
            g.kind
        ));
    }
    let base = Vec3::from_array(c.centre);
    let region = match c.container_shape {
        1 => {
            let s = Vec3::from_array(c.box_sides);
            FillRegion::Box {
                min: base - Vec3::new(0.5 * s.x, 0.5 * s.y, 0.0),
                max: base + Vec3::new(0.5 * s.x, 0.5 * s.y, s.z),
            }
        }
        2 => FillRegion::Cylinder {
            base,
            radius: c.cylinder[0],
            height: c.cylinder[1],
        },
        k => {
            return Err(err(
                c.max_particles_line + 1,
                format!("container shape {k} is not supported; use 1 (box) or 2 (cylinder)"),
            ))
        }
    };
    let [lo, hi] = g.radius;
    Ok(FillSpec {
        region,
        count: c.max_particles as usize,
        radius: if lo == hi {
            RadiusDistribution::Constant(lo)
        } else {
            RadiusDistribution::Uniform { min: lo, max: hi }
        },
        material: mat.name.clone(),
        velocity: Vec3::from_array(c.created_velocity),
        group: c.created_colour.clamp(0, u16::MAX as i64) as u16,
        settle: Default::default(),
        split_height: None,
    })
}

/// The wall material: one named like the vessel, else the first non-particle one.
fn wall_material(m: &MaterialFile, particle: &str) -> String {
    let names = || m.materials.iter().map(|x| x.name.as_str());
    names()
        .find(|n| {
            ["cylinder", "vessel", "wall"]
                .iter()
                .any(|k| n.to_lowercase().contains(k))
        })
        .or_else(|| names().find(|n| *n != particle))
        .unwrap_or(particle)
        .to_string()
}

/// The FT4 floor and vessel wall.
fn ft4_walls(material: &str) -> Vec<WallSpec> {
    let wall = |name: &str, shape| WallSpec {
        name: name.into(),
        material: material.into(),
        shape,
        velocity: None,
    };
    vec![
        wall(
            "floor",
            AnalyticShape::Plane {
                point: Vec3::ZERO,
                normal: Vec3::Z,
                radius: None,
            },
        ),
        wall(
            "vessel",
            AnalyticShape::CylinderInside {
                base: Vec3::ZERO,
                axis: Vec3::Z,
                radius: FT4_VESSEL_RADIUS,
                height: FT4_VESSEL_HEIGHT,
            },
        ),
    ]
}

/// The domain: GFX's box when it is given in Control.in, else a box around the FT4
/// walls and the filled bed.
fn domain(
    c: &ControlFile,
    fill: &FillSpec,
    cname: &str,
    notes: &mut Vec<String>,
    warnings: &mut Vec<String>,
) -> Result<DomainSpec, GfxError> {
    if c.box_source == 2 {
        let [x, y, z] = c.box_limits;
        notes.push("domain: the bounding box limits of Control.in".into());
        return Ok(DomainSpec {
            min: Vec3::new(x[0], y[0], z[0]),
            max: Vec3::new(x[1], y[1], z[1]),
        });
    }
    let rmax = fill.radius.max();
    let top = match place(&fill.region, fill.count, &fill.radius, 0) {
        Ok(p) => {
            let outside = p
                .iter()
                .filter(|(x, r)| x.truncate().length() + r > FT4_VESSEL_RADIUS)
                .count();
            if outside > 0 {
                warnings.push(format!("{cname}: {outside} created particles lie outside the FT4 vessel radius of {} mm (narrow the creation region)", FT4_VESSEL_RADIUS * 1e3));
            }
            p.iter().map(|(x, r)| x.z + r).fold(0.0, f64::max)
        }
        Err(e) => {
            return Err(GfxError {
                file: cname.into(),
                line: c.max_particles_line,
                message: format!("the particle creation region cannot hold the particles: {e}"),
            })
        }
    };
    let margin = 0.005_f64.max(4.0 * rmax);
    let half = FT4_VESSEL_RADIUS + margin;
    let zmax = FT4_VESSEL_HEIGHT.max(top) + margin;
    notes.push(format!("domain: GFX reads the bounding box from Geometry.in (not imported): a box around the FT4 walls and the created bed (top of the bed {:.1} mm)", top * 1e3));
    Ok(DomainSpec {
        min: Vec3::new(-half, -half, -margin),
        max: Vec3::new(half, half, zmax),
    })
}
