//! The FT4 powder rheometer (thesis ch. 3): the twisted blade moves down (and up) its
//! helix through the bed while its height, axial force and torque are sampled; the
//! report gives the flow energies (BFE, SE, a programme's cycles, SI, FRI), the bed the
//! blade met, ft4.csv, the plots, and the comparison with an FT4 export.
//!
//! - [`Ft4Spec`]: the scenario section `tester: Some(Ft4((blade: "blade", ...)))`;
//! - [`plugin::Ft4TesterPlugin`]: the sampling, bed-arrival and wedging systems;
//! - [`report`], [`plots`]: summary fields, ft4.csv and the figures;
//! - [`experiment`]: the FT4 export the run is compared with;
//! - [`analysis`]: the energies, the sampler and its records, the export CSV reader;
//! - [`geometry`]: the generated vessel and twisted two-bladed blade (`Ft4Vessel`,
//!   `Ft4Blade` wall shapes).

pub mod analysis;
pub mod experiment;
pub mod geometry;
pub mod motion;
pub mod plots;
pub mod plugin;
pub mod programme;
pub mod report;

use super::{Fields, Tester, TesterReport};
use crate::scenario::{LoadedScenario, Scenario, ScenarioError};
use crate::simulation::Simulation;
use crate::testers::ft4::analysis::arrival::BladeArrival;
use crate::testers::ft4::analysis::sampler::Ft4Sampler;
use crate::testers::ft4::analysis::wedge::BladeWedging;
use crate::testers::ft4::programme::SegmentKind;
use bevy_app::App;
use bevy_ecs::prelude::*;
use plugin::{Ft4TestBed, Ft4TesterPlugin};
use powdersim_systems::bed::cross_section_area;
use report::{blade_programme, FLOOR};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::path::Path;

/// FT4 tester settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ft4Spec {
    /// Name of the blade wall.
    pub blade: String,
    /// Sampling interval, s (thesis: 0.005 s).
    #[serde(default = "ft4_interval")]
    pub sample_interval: f64,
    /// Vessel inner diameter for the conditioned bulk density, m.
    #[serde(default = "ft4_diameter")]
    pub vessel_diameter: f64,
    /// Cycle whose downward test is the BFE (default: the first downward test).
    #[serde(default)]
    pub bfe_cycle: Option<u32>,
    /// FT4 export CSV (height mm, force N, torque mN·m) to compare with, relative to the scenario file.
    #[serde(default)]
    pub experiment: Option<String>,
}

fn ft4_interval() -> f64 {
    0.005
}

fn ft4_diameter() -> f64 {
    0.025
}

impl Ft4Spec {
    /// The blade's index among the app's wall bodies, if the scenario has the wall.
    fn blade_body(&self, s: &Scenario) -> Option<u16> {
        let i = s.walls.iter().position(|w| w.name == self.blade)?;
        let order = crate::app::wall_order(s);
        Some(order.iter().position(|&k| k == i).unwrap_or(i) as u16)
    }
}

impl Tester for Ft4Spec {
    fn headline_fields(&self) -> &'static [&'static str] {
        &[
            "bfe_mJ",
            "bfe_thesis_formula_mJ",
            "se_mJ_per_g",
            "bed_mass_g",
        ]
    }

    fn validate(&self, s: &Scenario) -> Vec<String> {
        let mut out = Vec::new();
        if !s.walls.iter().any(|w| w.name == self.blade) {
            let walls: Vec<&str> = s.walls.iter().map(|w| w.name.as_str()).collect();
            out.push(format!(
                "tester.Ft4.blade: no wall is called {:?} (walls: {})",
                self.blade,
                walls.join(", ")
            ));
        }
        if !(self.sample_interval.is_finite() && self.sample_interval > 0.0) {
            out.push("tester.Ft4.sample_interval: must be > 0 s (the thesis uses 0.005)".into());
        }
        if !(self.vessel_diameter.is_finite() && self.vessel_diameter > 0.0) {
            out.push("tester.Ft4.vessel_diameter: must be > 0 m".into());
        }
        let programme = s
            .walls
            .iter()
            .find(|w| w.name == self.blade)
            .and_then(|w| blade_programme(&w.motion));
        if let (Some(k), Some(p)) = (self.bfe_cycle, programme) {
            let downs: Vec<u32> = p
                .legs()
                .iter()
                .filter(|l| l.label.kind == SegmentKind::TestDown)
                .map(|l| l.label.cycle)
                .collect();
            if !downs.contains(&k) {
                out.push(format!(
                    "tester.Ft4.bfe_cycle: cycle {k} has no downward test (the blade's downward tests are cycles {downs:?})"
                ));
            }
        }
        out
    }

    fn validate_files(&self, loaded: &LoadedScenario) -> Vec<String> {
        match experiment::load_experiment(loaded, self) {
            Ok(_) => Vec::new(),
            Err(e) => vec![e],
        }
    }

    fn warnings(&self, s: &Scenario) -> Vec<String> {
        let mut out = Vec::new();
        for w in &s.walls {
            if let Some(p) = blade_programme(&w.motion) {
                let end = p.duration();
                if s.time.duration < end {
                    out.push(format!(
                        "time.duration: the run ends at {} s, before the blade {:?} ends its traverses at {end:.4} s: \
                         the rest of its programme is not run (set time.duration ≥ {end:.4})",
                        s.time.duration, w.name
                    ));
                }
            }
        }
        out
    }

    fn build(&self, app: &mut App, loaded: &LoadedScenario) -> Result<(), ScenarioError> {
        let s = &loaded.scenario;
        // a missing blade is refused by validate; without one there is nothing to sample
        if let (Some(body), Some(w)) = (
            self.blade_body(s),
            s.walls.iter().find(|w| w.name == self.blade),
        ) {
            app.add_plugins(Ft4TesterPlugin {
                blade: body,
                interval: self.sample_interval,
                programme: blade_programme(&w.motion),
                vessel_area: cross_section_area(self.vessel_diameter),
                floor: FLOOR,
            });
        }
        Ok(())
    }

    fn main_run_starts(&self, sim: &mut Simulation) {
        if let Some(mut s) = sim.world().get_resource_mut::<Ft4Sampler>() {
            s.samples.clear();
            s.labels.clear();
            s.work = Default::default();
            s.work_at_sample.clear();
            s.next = 0.0;
        }
        if let Some(mut a) = sim.world().get_resource_mut::<BladeArrival>() {
            a.reset();
        }
        self.after_split(sim);
    }

    fn splits(&self, world: &World) -> Vec<(f64, f64)> {
        world
            .get_resource::<Ft4Sampler>()
            .and_then(|s| s.programme.as_ref().map(|p| p.split_events()))
            .unwrap_or_default()
    }

    fn after_split(&self, sim: &mut Simulation) {
        let area = cross_section_area(self.vessel_diameter);
        let bed = Ft4TestBed {
            mass: sim.particle_mass(),
            state: sim.bed_state(area, FLOOR),
        };
        sim.world().insert_resource(bed);
    }

    fn tool_in_bed(&self, world: &World) -> bool {
        world
            .get_resource::<BladeArrival>()
            .is_some_and(|a| a.arrival.is_some())
    }

    fn save_state(&self, world: &World) -> Fields {
        let saved = plugin::Ft4State::capture(world);
        match serde_json::to_value(saved) {
            Ok(Value::Object(m)) => m,
            _ => Fields::new(),
        }
    }

    fn restore_state(&self, world: &mut World, saved: &Fields) -> Result<(), String> {
        let state: plugin::Ft4State = serde_json::from_value(Value::Object(saved.clone()))
            .map_err(|e| format!("the FT4 tester's saved state: {e}"))?;
        state.restore(world);
        Ok(())
    }

    fn report(&self, sim: &mut Simulation, out: &Path) -> anyhow::Result<TesterReport> {
        let experiment = experiment::load_experiment_or_warn(&sim.loaded, self);
        let w = sim.world();
        let (Some(sampler), Some(bed)) = (
            w.get_resource::<Ft4Sampler>(),
            w.get_resource::<Ft4TestBed>(),
        ) else {
            return Ok(TesterReport::default());
        };
        let series = report::Ft4Series {
            samples: &sampler.samples,
            labels: &sampler.labels,
            work: &sampler.work_at_sample,
            programme: sampler.programme.as_ref(),
            bfe_cycle: self.bfe_cycle,
        };
        let helix = series
            .programme
            .map_or(5f64.to_radians(), |p| p.helix_angle);
        let arrival = w.get_resource::<BladeArrival>().and_then(|a| a.arrival);
        let mut r = report::write_report(
            series,
            &report::Ft4Bed::new(bed.mass, bed.state, arrival),
            self.vessel_diameter,
            helix,
            experiment.as_ref(),
            out,
        )?;
        if let Some(wedge) = w.get_resource::<BladeWedging>() {
            r.wedged_particles_max = wedge.max_wedged;
            r.wedged_particles_max_time_s = (wedge.max_wedged > 0).then_some(wedge.time_of_max);
        }
        let console = report::console_lines(&r, out);
        let fields = match serde_json::to_value(&r)? {
            Value::Object(m) => m,
            _ => Fields::new(),
        };
        Ok(TesterReport { fields, console })
    }
}
