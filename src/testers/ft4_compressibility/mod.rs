//! The FT4 compressibility test: after the fill (and its split), a vented piston — a
//! load-controlled wall (`motion: ForceServo(...)`, the engine's servo on the measured
//! load) — steps the normal stress through a series (the instrument's 0.5, 1, 2, 4, 6,
//! 8, 10, 12, 15 kPa by default), holding each until the bed has settled, and the
//! report gives the compressibility 100 (h0 − h)/h0 (% volume change in the fixed-area
//! vessel) against the normal stress: compressibility.csv, the series, a plot and the
//! summary fields.
//!
//! A hold ends when `hold.min_time` has passed, the piston has moved less than
//! `hold.height_tolerance` × the bed height over the last `hold.window` and the mean
//! stress over that window is within `hold.stress_tolerance` of the target — or at
//! `hold.max_time`, when the step is reported as not settled. Compressed powder creeps
//! as a power law of time and never strictly stops, so the hold is a reported setting
//! (the instrument holds each step for about a minute; a simulation holds for tens of
//! milliseconds).
//!
//! The reference height h0 (`reference`): the instrument takes the split volume, but a
//! split made by removing the particles whose centres lie above the split height leaves
//! tops protruding by up to a radius, on which the piston rests at the first, lowest
//! stress — the split height would give a negative compressibility there. So the default
//! reference is the bed height at the end of the first step (`FirstStep`, that step's
//! compressibility is 0); `Split` takes the split height (or the bed's highest top
//! without a split) as the instrument does. summary.json gives both.

pub mod analysis;
pub mod plugin;
pub mod report;

use super::{Fields, Tester, TesterReport};
use crate::scenario::MotionSpec;
use crate::scenario::{LoadedScenario, ParticleSource, Scenario, ScenarioError, WallShape};
use crate::simulation::Simulation;
use bevy_app::App;
use bevy_ecs::prelude::*;
use plugin::{CompressionTest, CompressionTestPlugin};
use powdersim_systems::bed::cross_section_area;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// FT4 compressibility settings (`tester: Some(Ft4Compressibility((piston: "piston")))`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ft4CompressibilitySpec {
    /// Name of the piston wall: a downward-facing `Plane` with a `ForceServo` motion
    /// pressing along (0, 0, −1).
    pub piston: String,
    /// Vessel inner diameter, m (the stress is the load over its cross-section).
    #[serde(default = "vessel_diameter")]
    pub vessel_diameter: f64,
    /// Normal stresses of the steps, Pa, increasing.
    #[serde(default = "ft4_stresses")]
    pub normal_stresses: Vec<f64>,
    /// When a hold ends.
    #[serde(default)]
    pub hold: HoldSpec,
    /// Interval of the piston samples (height, stress), s.
    #[serde(default = "sample_interval")]
    pub sample_interval: f64,
    /// The reference height h0 of the volume change (see the module doc).
    #[serde(default)]
    pub reference: ReferenceHeight,
}

/// Which bed height the volume change is measured from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum ReferenceHeight {
    /// The bed height under the first (lowest) stress, at the end of its hold.
    #[default]
    FirstStep,
    /// The split height (the instrument's split volume), or the highest top without one.
    Split,
}

/// When a step's hold ends (see the module doc).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HoldSpec {
    /// Shortest hold, s.
    pub min_time: f64,
    /// Longest hold, s (the step is then reported as not settled).
    pub max_time: f64,
    /// Window over which the piston must have stopped, s.
    pub window: f64,
    /// Largest piston movement over the window, as a fraction of the bed height.
    pub height_tolerance: f64,
    /// Largest deviation of the window's mean stress from the target, as a fraction.
    pub stress_tolerance: f64,
}

impl Default for HoldSpec {
    fn default() -> Self {
        HoldSpec {
            min_time: 0.02,
            max_time: 0.3,
            window: 0.01,
            height_tolerance: 2e-4,
            stress_tolerance: 0.02,
        }
    }
}

fn vessel_diameter() -> f64 {
    0.025
}

fn ft4_stresses() -> Vec<f64> {
    vec![
        500.0, 1000.0, 2000.0, 4000.0, 6000.0, 8000.0, 10000.0, 12000.0, 15000.0,
    ]
}

fn sample_interval() -> f64 {
    1e-3
}

impl Ft4CompressibilitySpec {}

impl Tester for Ft4CompressibilitySpec {
    fn headline_fields(&self) -> &'static [&'static str] {
        &[
            "compressibility_percent",
            "compressibility_at_stress_kPa",
            "compressibility_bed_mass_g",
        ]
    }

    fn validate(&self, s: &Scenario) -> Vec<String> {
        let mut out = Vec::new();
        let field = "tester.Ft4Compressibility";
        match s.walls.iter().find(|w| w.name == self.piston) {
            None => out.push(super::no_such_wall(
                s,
                &format!("{field}.piston"),
                &self.piston,
            )),
            Some(w) => {
                let down = powdersim_systems::Vec3::NEG_Z;
                match &w.motion {
                    MotionSpec::ForceServo(servo) if servo.unit_direction().dot(down) > 1.0 - 1e-9 => {}
                    _ => out.push(format!(
                        "{field}.piston: wall {:?} must have motion ForceServo((direction: (0.0, 0.0, -1.0), gain: ..., max_speed: ...)) (the piston is load-controlled)",
                        w.name
                    )),
                }
                let faces_down = matches!(&w.shape, WallShape::Plane { normal, .. } if normal.normalize_or_zero().dot(down) > 1.0 - 1e-9);
                if !faces_down || w.pose.angle != 0.0 {
                    out.push(format!(
                        "{field}.piston: wall {:?} must be a Plane with normal (0.0, 0.0, -1.0) and no pose rotation (the piston face)",
                        w.name
                    ));
                }
            }
        }
        if !(self.vessel_diameter.is_finite() && self.vessel_diameter > 0.0) {
            out.push(format!(
                "{field}.vessel_diameter: must be > 0 m (FT4: 0.025)"
            ));
        }
        let rising = self.normal_stresses.windows(2).all(|w| w[1] > w[0]);
        if self.normal_stresses.is_empty()
            || !rising
            || self
                .normal_stresses
                .iter()
                .any(|s| !(s.is_finite() && *s > 0.0))
        {
            out.push(format!(
                "{field}.normal_stresses: must be positive, increasing stresses in Pa (FT4: [500, 1000, 2000, 4000, 6000, 8000, 10000, 12000, 15000]); got {:?}",
                self.normal_stresses
            ));
        }
        let h = &self.hold;
        let positive = [
            ("hold.min_time", h.min_time),
            ("hold.max_time", h.max_time),
            ("hold.window", h.window),
            ("hold.height_tolerance", h.height_tolerance),
            ("hold.stress_tolerance", h.stress_tolerance),
            ("sample_interval", self.sample_interval),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                out.push(format!("{field}.{name}: must be > 0, got {v}"));
            }
        }
        if h.max_time < h.min_time || h.window > h.max_time {
            out.push(format!(
                "{field}.hold: needs window ≤ max_time and min_time ≤ max_time (got window {}, min {}, max {})",
                h.window, h.min_time, h.max_time
            ));
        }
        if self.sample_interval > h.window / 3.0 {
            out.push(format!(
                "{field}.sample_interval: {} s leaves fewer than 3 samples in hold.window ({} s): make it smaller",
                self.sample_interval, h.window
            ));
        }
        out
    }

    fn build(&self, app: &mut App, loaded: &LoadedScenario) -> Result<(), ScenarioError> {
        let s = &loaded.scenario;
        let Some((i, body)) = super::named_wall(s, &self.piston) else {
            return Ok(());
        };
        let w = &s.walls[i];
        let face = match &w.shape {
            WallShape::Plane { point, .. } => point.z + w.pose.translation.z,
            _ => w.pose.translation.z,
        };
        app.add_plugins(CompressionTestPlugin {
            test: CompressionTest::new(
                body,
                cross_section_area(self.vessel_diameter),
                self.normal_stresses.clone(),
                self.hold,
                self.sample_interval,
                face,
                self.reference,
            ),
        });
        Ok(())
    }

    fn main_run_starts(&self, sim: &mut Simulation) {
        let split = match &sim.loaded.scenario.particles {
            ParticleSource::Fill(f) => f.split_height,
            _ => None,
        };
        let h0 = split.unwrap_or_else(|| sim.bed_top());
        let mass = sim.particle_mass();
        if let Some(mut t) = sim.world().get_resource_mut::<CompressionTest>() {
            t.start(h0, mass);
        }
    }

    fn tool_in_bed(&self, world: &World) -> bool {
        world
            .get_resource::<CompressionTest>()
            .is_some_and(|t| t.series.iter().any(|s| s.stress > 0.0))
    }

    fn finished(&self, world: &World) -> bool {
        world
            .get_resource::<CompressionTest>()
            .is_some_and(|t| t.done)
    }

    fn save_state(&self, world: &World) -> Fields {
        super::save_resource::<CompressionTest>(world, "compression_test")
    }

    fn restore_state(&self, world: &mut World, saved: &Fields) -> Result<(), String> {
        super::restore_resource::<CompressionTest>(
            world,
            saved,
            "compression_test",
            "the compressibility test",
        )
    }

    fn report(&self, sim: &mut Simulation, out: &Path) -> anyhow::Result<TesterReport> {
        let Some(test) = sim.world().get_resource::<CompressionTest>().cloned() else {
            return Ok(TesterReport::default());
        };
        report::write_report(&test, out)
    }
}
