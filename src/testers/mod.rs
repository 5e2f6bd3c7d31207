//! Powder testers: each one self-contained in its own module — its scenario section, its
//! plugin and systems, its report (summary.json fields, CSV series, plots) and its
//! experiment import — reached by the run driver, `check`, `sweep` and `study` only
//! through the [`Tester`] trait.
//!
//! Adding a tester is a module beside `ft4/` and `collision/` and one line in
//! [`register_testers!`] below: the line names the scenario section (`tester: Some(Name(
//! ...))`) and the settings type, which implements [`Tester`]. Nothing in the engine
//! (powdersim-systems), the run driver or the CLI changes.

pub mod collision;
pub mod drum;
pub mod ft4;
pub mod ft4_compressibility;
pub mod ft4_shear_cell;
pub mod hopper;
pub mod profile;
pub mod repose;

use crate::scenario::{LoadedScenario, Scenario, ScenarioError};
use crate::simulation::Simulation;
use bevy_app::App;
use bevy_ecs::world::World;
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};
use std::path::Path;

/// A tester's saved state or summary fields: named JSON values.
pub type Fields = Map<String, Value>;

/// What a tester reports at the end of a run.
#[derive(Clone, Debug, Default)]
pub struct TesterReport {
    /// Fields merged into summary.json (at its top level, so sweeps and studies read them
    /// by name, e.g. `bfe_mJ`).
    pub fields: Fields,
    /// Lines the CLI prints after a run.
    pub console: Vec<String>,
}

impl TesterReport {
    /// The report whose summary fields are `report`'s serialized fields (a report that
    /// does not serialize to a JSON object gives none).
    pub fn from_serialized<T: Serialize>(
        report: &T,
        console: Vec<String>,
    ) -> anyhow::Result<TesterReport> {
        let fields = match serde_json::to_value(report)? {
            Value::Object(m) => m,
            _ => Fields::new(),
        };
        Ok(TesterReport { fields, console })
    }
}

/// A powder tester: the interface through which the run driver, `check`, `sweep` and
/// `study` reach it. Every method but [`Tester::build`] and [`Tester::report`] has a
/// default that does nothing, so a tester implements only what it uses.
pub trait Tester {
    /// Problems with the tester's section in `s` (each names the field and the fix);
    /// `check` and `run` refuse a scenario with any.
    fn validate(&self, _s: &Scenario) -> Vec<String> {
        Vec::new()
    }
    /// Problems with the files the section names (read now, so that a bad one fails
    /// before the run), each naming the file and the fix.
    fn validate_files(&self, _loaded: &LoadedScenario) -> Vec<String> {
        Vec::new()
    }
    /// Warnings `check` prints (the scenario still runs).
    fn warnings(&self, _s: &Scenario) -> Vec<String> {
        Vec::new()
    }
    /// Adds the tester's plugins and resources to the app built from `loaded`.
    fn build(&self, app: &mut App, loaded: &LoadedScenario) -> Result<(), ScenarioError>;
    /// The main run starts (after a fill and its split): forget what the fill saw and
    /// measure the bed the test starts with.
    fn main_run_starts(&self, _sim: &mut Simulation) {}
    /// Splits the tester asks for during the main run: (simulated time, height), in time
    /// order; the driver removes the particles above each height at its time.
    fn splits(&self, _world: &World) -> Vec<(f64, f64)> {
        Vec::new()
    }
    /// After the driver made one of those splits.
    fn after_split(&self, _sim: &mut Simulation) {}
    /// Whether the test is over: the run then ends (status "completed") before
    /// `time.duration`.
    fn finished(&self, _world: &World) -> bool {
        false
    }
    /// Whether the tool has met the bed; from then the run reports its speed separately
    /// (`blade_in_bed_particle_steps_per_second`, what `bench --scene` measures).
    fn tool_in_bed(&self, _world: &World) -> bool {
        false
    }
    /// What the tester gathered so far, for run_state.json (merged into each saved
    /// state, so the names must not clash with the driver's).
    fn save_state(&self, _world: &World) -> Fields {
        Fields::new()
    }
    /// Puts a saved state back into the world of a resumed run.
    fn restore_state(&self, _world: &mut World, _saved: &Fields) -> Result<(), String> {
        Ok(())
    }
    /// The summary.json fields that are this tester's headline results: the columns a
    /// sweep over a scenario with this tester tabulates when its file names no `metrics`.
    fn headline_fields(&self) -> &'static [&'static str] {
        &[]
    }
    /// Writes the tester's files into `out` and returns its summary fields.
    fn report(&self, sim: &mut Simulation, out: &Path) -> anyhow::Result<TesterReport>;
}

/// Declares the registered testers: the `TesterSpec` enum of the scenario's `tester`
/// section (one variant per tester, its settings type inside) and the dispatch to each
/// settings type's [`Tester`] implementation.
macro_rules! register_testers {
    ($( $(#[$doc:meta])* $variant:ident($spec:ty) ),* $(,)?) => {
        /// A powder tester driving the run and reporting its measurements (the
        /// scenario's `tester` section).
        #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
        pub enum TesterSpec {
            $( $(#[$doc])* $variant($spec), )*
        }

        impl TesterSpec {
            /// The tester behind this section.
            pub fn tester(&self) -> &dyn Tester {
                match self {
                    $( TesterSpec::$variant(s) => s, )*
                }
            }

            /// The section's name as a scenario writes it (`tester: Some(Ft4(...))`).
            pub fn name(&self) -> &'static str {
                match self {
                    $( TesterSpec::$variant(_) => stringify!($variant), )*
                }
            }
        }
    };
}

register_testers! {
    /// The FT4 rheometer: the blade (a wall moving along `Ft4Helix` or an
    /// `Ft4Programme`) is sampled and the flow energies (BFE on the way down, SE on the
    /// way up) reported.
    Ft4(ft4::Ft4Spec),
    /// A binary-collision probe: the first contact of particles `a` and `b` (ids), whose
    /// restitution and contact time summary.json reports beside the analytic values.
    Collision(collision::CollisionSpec),
    /// The FT4 compressibility test: a load-controlled piston steps the normal stress
    /// and the volume change is reported against it.
    Ft4Compressibility(ft4_compressibility::Ft4CompressibilitySpec),
    /// The FT4 rotational shear cell: a bladed head under a load-controlled normal stress
    /// pre-shears and shears the bed; the yield locus and flow function are reported.
    Ft4ShearCell(ft4_shear_cell::Ft4ShearCellSpec),
    /// A rotating drum: the dynamic angle of repose of the bed's free surface, the
    /// Froude number and the flow regime.
    Drum(drum::DrumSpec),
    /// The angle of repose of a heap: the slope of its surface profile about a vertical
    /// axis, fitted at the end of the run.
    Repose(repose::ReposeSpec),
    /// Hopper discharge: the steady mass flow rate through a flat-bottomed silo's
    /// orifice, and the resting fill's base load (Janssen).
    Hopper(hopper::HopperSpec),
}

/// The wall called `name`: its index in the scenario and its body index in the app
/// (walls present from the start first, then those entering after the fill).
pub fn named_wall(s: &Scenario, name: &str) -> Option<(usize, u16)> {
    let i = s.walls.iter().position(|w| w.name == name)?;
    let order = crate::app::wall_order(s);
    Some((i, order.iter().position(|&k| k == i).unwrap_or(i) as u16))
}

/// The error for a tester `field` naming a wall `name` the scenario does not have.
pub fn no_such_wall(s: &Scenario, field: &str, name: &str) -> String {
    let walls: Vec<&str> = s.walls.iter().map(|w| w.name.as_str()).collect();
    format!(
        "{field}: no wall is called {name:?} (walls: {})",
        walls.join(", ")
    )
}

/// A tester's state resource `T` as run_state.json fields: one object under `key`
/// (nothing when the world has no `T`).
pub fn save_resource<T: bevy_ecs::resource::Resource + Serialize>(
    world: &World,
    key: &str,
) -> Fields {
    let mut f = Fields::new();
    if let Some(Ok(v @ Value::Object(_))) = world.get_resource::<T>().map(serde_json::to_value) {
        f.insert(key.into(), v);
    }
    f
}

/// Puts the state resource `T` saved under `key` back into `world`; the error names
/// `what` it is.
pub fn restore_resource<T: bevy_ecs::resource::Resource + serde::de::DeserializeOwned>(
    world: &mut World,
    saved: &Fields,
    key: &str,
    what: &str,
) -> Result<(), String> {
    let v = saved
        .get(key)
        .ok_or_else(|| format!("no {key} in the saved state"))?;
    let t: T =
        serde_json::from_value(v.clone()).map_err(|e| format!("{what}'s saved state: {e}"))?;
    world.insert_resource(t);
    Ok(())
}

/// The tester of scenario `s`, if it has one.
pub fn of(s: &Scenario) -> Option<&dyn Tester> {
    s.tester.as_ref().map(TesterSpec::tester)
}
