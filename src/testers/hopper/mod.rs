//! Hopper discharge (`tester: Some(Hopper((silo: "silo", plate: "plate", ...)))`): a
//! flat-bottomed silo — a vertical `CylinderInside` wall standing on a `Plane` with a
//! `hole_radius` (the orifice) — filled and settled with the orifice closed by a `gate`
//! wall (a disk under it), which its `Phases` motion takes away when the main run
//! starts. When the main run starts the resting fill is measured (mass, fill height,
//! bulk density, the load on the base and the Janssen stress ratio that load implies);
//! from then every `sample_interval` the mass still above the plate is recorded, and the
//! discharge rate is the slope of a least-squares line through the discharged mass
//! against time over the steady part: from `measure_from` after the opening until the
//! column above the plate is lower than `min_fill_height` (or to the end of the run when
//! particles are recycled, which keeps the column's height).
//!
//! A silo without an orifice is Janssen's: its base load is then the mean over the
//! samples from `measure_from` on. A poured fill leaves the wall friction only partly
//! mobilised (the column barely settles after the grains land); lowering the plate a
//! fraction of a diameter (its `Phases` motion) mobilises it, as Vanel & Clément (1999,
//! Eur. Phys. J. B 11:525) did by moving the column against its base.
//!
//! The Beverloo fit over several orifice sizes (from a sweep's runs) is
//! [`analysis::beverloo_fit_fixed`] / [`analysis::beverloo_fit_free`]; the Janssen fit
//! over several fill heights is [`analysis::janssen_fit_k`].

pub mod analysis;
pub mod fit;
pub mod plugin;
pub mod report;

use super::{no_such_wall, restore_resource, save_resource, Fields, Tester, TesterReport};
use crate::scenario::{LoadedScenario, MotionSpec, Scenario, ScenarioError, WallShape};
use crate::simulation::Simulation;
use bevy_app::App;
use bevy_ecs::world::World;
use plugin::{HopperPlugin, HopperRecord, Recycling, SiloFrame, SiloStart};
use powdersim_systems::components::{Mass, Position, Radius};
use powdersim_systems::walls::{BodyLoad, WallBody};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Hopper-discharge settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HopperSpec {
    /// The silo's wall: a vertical `CylinderInside`.
    pub silo: String,
    /// The silo's flat bottom: a `Plane` facing up with `hole_radius` (the orifice)
    /// centred on the silo's axis.
    pub plate: String,
    /// The wall that closes the orifice during the fill and moves away when the main run
    /// starts (none: the orifice is open from the start, or the silo rests for a
    /// Janssen measurement with no hole).
    #[serde(default)]
    pub gate: Option<String>,
    /// Time between samples of the silo's mass, s.
    #[serde(default = "default_interval")]
    pub sample_interval: f64,
    /// Time after the opening from which the discharge is steady, s.
    #[serde(default = "default_measure_from")]
    pub measure_from: f64,
    /// Put particles that fell through the orifice back on top of the column (the
    /// column's height, and so the discharge, stays steady with a small fill).
    #[serde(default)]
    pub recycle: bool,
    /// Without recycling, the fit ends (and the run with it) once the column above the
    /// plate is lower than this, m (default: twice the orifice diameter).
    #[serde(default)]
    pub min_fill_height: Option<f64>,
}

fn default_interval() -> f64 {
    0.002
}
fn default_measure_from() -> f64 {
    0.1
}

impl HopperSpec {
    /// The silo's frame from the walls, or what is wrong with them.
    pub fn frame(&self, s: &Scenario) -> Result<SiloFrame, String> {
        let find = |field: &str, name: &str| {
            s.walls
                .iter()
                .find(|w| w.name == name)
                .ok_or_else(|| no_such_wall(s, field, name))
        };
        let silo = find("tester.Hopper.silo", &self.silo)?;
        let WallShape::CylinderInside {
            base, axis, radius, ..
        } = silo.shape
        else {
            return Err(format!(
                "tester.Hopper.silo: wall {:?} is not a CylinderInside (the silo is the inside of a vertical cylinder)",
                self.silo
            ));
        };
        if (axis.normalize_or_zero() - powdersim_systems::Vec3::Z).length() > 1e-9
            || silo.pose.angle != 0.0
        {
            return Err(format!(
                "walls ({}).shape.axis: the silo must stand upright: give axis (0, 0, 1) and no pose rotation",
                silo.name
            ));
        }
        let centre = base + silo.pose.translation;
        let plate = find("tester.Hopper.plate", &self.plate)?;
        let WallShape::Plane {
            point,
            normal,
            hole_radius,
            ..
        } = plate.shape
        else {
            return Err(format!(
                "tester.Hopper.plate: wall {:?} is not a Plane (the silo's bottom is a plane with hole_radius)",
                self.plate
            ));
        };
        let point = point + plate.pose.translation;
        if (normal.normalize_or_zero() - powdersim_systems::Vec3::Z).length() > 1e-9
            || plate.pose.angle != 0.0
        {
            return Err(format!(
                "walls ({}).shape.normal: the silo's bottom must face up: give normal (0, 0, 1)",
                plate.name
            ));
        }
        let off_axis = ((point.x - centre.x).powi(2) + (point.y - centre.y).powi(2)).sqrt();
        if hole_radius.is_some() && off_axis > 1e-9 {
            return Err(format!(
                "walls ({}).shape.point: the orifice must be centred on the silo's axis ({:.4e}, {:.4e}): give \
                 point (x, y) of the axis",
                plate.name, centre.x, centre.y
            ));
        }
        if let Some(h) = hole_radius {
            if h >= radius {
                return Err(format!(
                    "walls ({}).shape.hole_radius: the orifice ({h} m) must be narrower than the silo ({radius} m)",
                    plate.name
                ));
            }
        }
        if let Some(g) = &self.gate {
            let gate = find("tester.Hopper.gate", g)?;
            let covers = match gate.shape {
                WallShape::Plane {
                    radius: r,
                    hole_radius: None,
                    ..
                } => r.is_none_or(|r| r >= hole_radius.unwrap_or(0.0)),
                _ => false,
            };
            if !covers {
                return Err(format!(
                    "tester.Hopper.gate: wall {g:?} must be a Plane disk at least as wide as the orifice (radius ≥ \
                     {} m) without a hole",
                    hole_radius.unwrap_or(0.0)
                ));
            }
            if matches!(gate.motion, MotionSpec::Fixed) {
                return Err(format!(
                    "walls ({g}).motion: the gate never moves, so the orifice never opens: give Phases that take it \
                     down and away when the main run starts, e.g. Phases([(duration: 0.02, linear: (0, 0, -2), \
                     angular: (0, 0, 0)), (duration: 1, linear: (0, 0, 0), angular: (0, 0, 0))])"
                ));
            }
        }
        Ok(SiloFrame {
            centre: (centre.x, centre.y),
            plate_height: point.z,
            silo_radius: radius,
            orifice_radius: hole_radius.unwrap_or(0.0),
        })
    }

    /// The column height below which the fit ends without recycling, m.
    pub fn min_height(&self, frame: &SiloFrame) -> f64 {
        self.min_fill_height.unwrap_or(4.0 * frame.orifice_radius)
    }
}

impl Tester for HopperSpec {
    fn headline_fields(&self) -> &'static [&'static str] {
        &[
            "hopper_orifice_diameter_mm",
            "hopper_rate_kg_s",
            "hopper_bulk_density_kg_m3",
            "hopper_fill_height_mm",
            "hopper_base_load_n",
        ]
    }

    fn validate(&self, s: &Scenario) -> Vec<String> {
        let mut out = Vec::new();
        if let Err(e) = self.frame(s) {
            out.push(e);
        }
        match s.physics.gravity {
            Some(g) if g.x == 0.0 && g.y == 0.0 && g.z < 0.0 => {}
            _ => out.push(
                "physics.gravity: the silo discharges under gravity along −z: give e.g. Some((0.0, 0.0, -9.81))"
                    .into(),
            ),
        }
        if !(self.sample_interval.is_finite() && self.sample_interval > 0.0) {
            out.push(format!(
                "tester.Hopper.sample_interval: {} must be > 0 s",
                self.sample_interval
            ));
        }
        if !(self.measure_from.is_finite() && self.measure_from >= 0.0) {
            out.push(format!(
                "tester.Hopper.measure_from: {} must be ≥ 0 s",
                self.measure_from
            ));
        }
        if let Some(h) = self.min_fill_height {
            if !(h.is_finite() && h >= 0.0) {
                out.push(format!("tester.Hopper.min_fill_height: {h} must be ≥ 0 m"));
            }
        }
        if s.time.duration > 0.0 && s.time.duration <= self.measure_from {
            out.push(format!(
                "tester.Hopper.measure_from: {} s is not before time.duration {} s: nothing would be measured",
                self.measure_from, s.time.duration
            ));
        }
        out
    }

    fn build(&self, app: &mut App, loaded: &LoadedScenario) -> Result<(), ScenarioError> {
        let s = &loaded.scenario;
        let frame = self.frame(s).map_err(ScenarioError)?;
        app.add_plugins(HopperPlugin {
            record: HopperRecord {
                frame,
                interval: self.sample_interval,
                next: 0.0,
                recycling: self.recycle.then_some(Recycling {
                    drop: 0.0,
                    insert_height: f64::INFINITY,
                    seed: s.seed,
                }),
                start: SiloStart::default(),
                recycled_kg: 0.0,
                recycled: 0,
                base_walls: std::iter::once(self.plate.clone())
                    .chain(self.gate.clone())
                    .collect(),
                samples: Vec::new(),
            },
        });
        Ok(())
    }

    fn main_run_starts(&self, sim: &mut Simulation) {
        let w = sim.world();
        let (frame, names) = {
            let r = w.resource::<HopperRecord>();
            (r.frame, r.base_walls.clone())
        };
        let base_load = plugin::base_load(w.query::<(&WallBody, &BodyLoad)>().iter(w), &names);
        let inside: Vec<(powdersim_systems::Vec3, f64, f64)> = w
            .query::<(&Position, &Radius, &Mass)>()
            .iter(w)
            .filter(|(x, ..)| x.0.z > frame.plate_height)
            .map(|(x, r, m)| (x.0, r.0, m.mass))
            .collect();
        let mass: f64 = inside.iter().map(|p| p.2).sum();
        let n = inside.len();
        let spheres: Vec<(powdersim_systems::Vec3, f64)> =
            inside.iter().map(|p| (p.0, p.1)).collect();
        let surface = powdersim_systems::bed::bed_surface(&spheres).unwrap_or(frame.plate_height);
        let top = powdersim_systems::bed::highest_top(&spheres).unwrap_or(frame.plate_height);
        let fill_height = surface - frame.plate_height;
        let area = std::f64::consts::PI * frame.silo_radius.powi(2);
        let max_diameter = 2.0 * inside.iter().map(|p| p.1).fold(0.0, f64::max);
        let start = SiloStart {
            mass_kg: mass,
            particles: n,
            fill_height,
            bulk_density: if fill_height > 0.0 {
                mass / (area * fill_height)
            } else {
                0.0
            },
            base_load,
            mean_diameter: if n > 0 {
                2.0 * inside.iter().map(|p| p.1).sum::<f64>() / n as f64
            } else {
                0.0
            },
            max_diameter,
        };
        // forget what the fill saw: the record starts with the opening
        let mut rec = w.resource_mut::<HopperRecord>();
        rec.start = start;
        rec.samples.clear();
        rec.next = 0.0;
        rec.recycled = 0;
        rec.recycled_kg = 0.0;
        if let Some(rc) = rec.recycling.as_mut() {
            rc.drop = 1.5 * max_diameter;
            rc.insert_height = top + 0.55 * max_diameter;
        }
    }

    fn finished(&self, world: &World) -> bool {
        let rec = world.resource::<HopperRecord>();
        if rec.recycling.is_some() || rec.frame.orifice_radius == 0.0 {
            return false;
        }
        let Some(&(t, _, inside, _)) = rec.samples.last() else {
            return false;
        };
        t > self.measure_from && report::column_height(rec, inside) < self.min_height(&rec.frame)
    }

    fn save_state(&self, world: &World) -> Fields {
        save_resource::<HopperRecord>(world, "hopper")
    }

    fn restore_state(&self, world: &mut World, saved: &Fields) -> Result<(), String> {
        restore_resource::<HopperRecord>(world, saved, "hopper", "the hopper test")
    }

    fn report(&self, sim: &mut Simulation, out: &Path) -> anyhow::Result<TesterReport> {
        let s = sim.loaded.scenario.clone();
        let g = s.physics.gravity.map_or(9.81, |g| g.length());
        let mu_wall = wall_friction(sim, &s, &self.silo);
        let rec = sim.world().resource::<HopperRecord>().clone();
        report::write_report(&rec, self, g, mu_wall, out)
    }
}

/// Friction between the particles (the first one's material) and the silo's wall.
fn wall_friction(sim: &mut Simulation, s: &Scenario, silo: &str) -> Option<f64> {
    let wall_material = s.walls.iter().find(|w| w.name == silo)?.material.clone();
    let w = sim.world();
    let m = w
        .query::<&powdersim_systems::components::MaterialId>()
        .iter(w)
        .next()?
        .0;
    let table = w.get_resource::<powdersim_systems::material::PairTable>()?;
    let wm = table.index_of(&wall_material)?;
    Some(table.get(m, wm).mu)
}
