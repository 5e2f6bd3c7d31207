//! Import of GFX input files (`Material.in`, `Control.in`, thesis appendix A) into a
//! powdersim [`Scenario`].
//!
//! GFX takes walls and the bounding box from its `Geometry.in`, which is not read: the
//! scenario gets the FT4 defaults (floor plane at z = 0 and a 25 mm × 72 mm vessel wall).
//! Everything GFX can do that powdersim cannot is listed in [`GfxImport::unsupported`].

mod control;
mod lines;
mod map;
mod material;

pub use control::{parse_control_in, ControlFile, GfxGroup};
pub use lines::{classify, DataLine, Token};
pub use material::{parse_material_in, GfxMaterial, MaterialFile};

use crate::scenario::{
    DtSpec, NeighbourSpec, OutputSpec, ParticleSource, PhysicsSpec, Scenario, TimeSpec,
};
use map::{domain, fill_spec, ft4_walls, wall_material};
use powdersim_systems::neighbour::RebuildRule;
use powdersim_systems::resources::Integrator;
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
            rolling_resistance: c.rolling,
            cohesion: c.cohesion,
            ..PhysicsSpec::default()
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
        guards: Default::default(),
        output: OutputSpec {
            log_interval: c.log_interval,
            restart_interval: (c.restart_interval > 0.0).then_some(c.restart_interval),
            vtk: None,
            ensight: None,
        },
        tester: None,
    };
    Ok(GfxImport {
        scenario,
        unsupported,
        warnings,
        notes,
    })
}
