//! The rotating drum (`tester: Some(Drum((drum: "drum", ...)))`): a `CylinderInside`
//! wall turning about its own axis (its `motion` a `Constant` angular velocity along the
//! axis, or `Phases` whose last phase turns it — a still first phase lets a fill settle);
//! from `measure_from` on, every `sample_interval` the free surface of the bed in the
//! drum's cross-section is fitted with a straight line over the middle `fit_fraction` of
//! its chord (the dynamic angle of repose); the report gives the angle's mean and spread,
//! the Froude number ω²R/g and the regime it puts the drum in ([`analysis::regime`]).
//! A quasi-2D slice: the drum's length is a few particle diameters between two end
//! walls the scenario makes frictionless (a pair override), so that they hold the bed
//! without dragging it.

pub mod analysis;
pub mod plugin;
pub mod report;

use super::{no_such_wall, restore_resource, save_resource, Fields, Tester, TesterReport};
use crate::scenario::{LoadedScenario, MotionSpec, Scenario, ScenarioError, WallShape};
use crate::simulation::Simulation;
use bevy_app::App;
use bevy_ecs::world::World;
use plugin::{DrumFrame, DrumPlugin, DrumSamples};
use powdersim_systems::Vec3;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Rotating-drum settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DrumSpec {
    /// The drum wall: a `CylinderInside` turning about its axis.
    pub drum: String,
    /// Simulated time from which the surface is measured (the drum has turned long
    /// enough for the flow to be steady), s.
    pub measure_from: f64,
    /// Time between surface samples, s.
    #[serde(default = "default_interval")]
    pub sample_interval: f64,
    /// Bins across the bed's chord for the surface profile.
    #[serde(default = "default_bins")]
    pub bins: usize,
    /// Middle fraction of the chord the line is fitted to (the toe and shoulder left out).
    #[serde(default = "default_fit_fraction")]
    pub fit_fraction: f64,
}

fn default_interval() -> f64 {
    0.01
}
fn default_bins() -> usize {
    16
}
fn default_fit_fraction() -> f64 {
    0.6
}

/// The drum's geometry and turn as the scenario gives them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DrumGeometry {
    /// A point on the axis in the middle of the drum, m.
    pub centre: Vec3,
    /// Unit axis.
    pub axis: Vec3,
    /// Inner radius, m.
    pub radius: f64,
    /// Angular velocity along the axis once turning, rad/s.
    pub omega: f64,
}

impl DrumSpec {
    /// The drum's geometry and rate, or what is wrong with the wall.
    pub fn geometry(&self, s: &Scenario) -> Result<DrumGeometry, String> {
        let w = s
            .walls
            .iter()
            .find(|w| w.name == self.drum)
            .ok_or_else(|| no_such_wall(s, "tester.Drum.drum", &self.drum))?;
        let WallShape::CylinderInside {
            base,
            axis,
            radius,
            height,
        } = w.shape
        else {
            return Err(format!(
                "tester.Drum.drum: wall {:?} is not a CylinderInside (the drum is the inside of a cylinder)",
                self.drum
            ));
        };
        if w.pose.angle != 0.0 {
            return Err(format!(
                "walls ({}).pose: the drum must not be rotated by its pose (give the direction in shape.axis)",
                w.name
            ));
        }
        let axis = axis.normalize_or_zero();
        let turning = match &w.motion {
            MotionSpec::Constant { linear, angular } if *linear == Vec3::ZERO => Some(*angular),
            MotionSpec::Phases(p) if p.iter().all(|ph| ph.linear == Vec3::ZERO) => {
                p.last().map(|ph| ph.angular)
            }
            _ => None,
        };
        let Some(angular) = turning else {
            return Err(format!(
                "walls ({}).motion: the drum must turn about its axis without moving: give Constant((linear: \
                 (0, 0, 0), angular: ω·axis)) or Phases whose last phase turns it",
                w.name
            ));
        };
        if (angular - angular.dot(axis) * axis).length() > 1e-9 * angular.length().max(1.0) {
            return Err(format!(
                "walls ({}).motion: the angular velocity {angular:?} is not along the drum's axis {axis:?}",
                w.name
            ));
        }
        // the motion turns the body about its origin: the axis must pass through it
        if (base - base.dot(axis) * axis).length() > 1e-9 {
            return Err(format!(
                "walls ({}).shape.base: the drum's axis must pass through the body origin (the motion turns \
                 the body about it): give base on the axis through the pose's translation, e.g. (0, -w/2, 0)",
                w.name
            ));
        }
        Ok(DrumGeometry {
            centre: w.pose.translation + base + 0.5 * height * axis,
            axis,
            radius,
            omega: angular.dot(axis),
        })
    }
}

impl Tester for DrumSpec {
    fn headline_fields(&self) -> &'static [&'static str] {
        &[
            "drum_angle_deg",
            "drum_angle_sd_deg",
            "drum_froude",
            "drum_regime",
        ]
    }

    fn validate(&self, s: &Scenario) -> Vec<String> {
        let mut out = Vec::new();
        match (self.geometry(s), s.physics.gravity) {
            (Err(e), _) => out.push(e),
            (Ok(_), None) => out.push("physics.gravity: the drum needs gravity (the bed's surface is measured against it)".into()),
            (Ok(d), Some(g)) => {
                if (g - g.dot(d.axis) * d.axis).length() < 1e-6 * g.length().max(1e-30) {
                    out.push("tester.Drum: gravity is along the drum's axis: turn the drum's axis horizontal".into());
                }
            }
        }
        if !(self.measure_from.is_finite() && self.measure_from >= 0.0) {
            out.push(format!(
                "tester.Drum.measure_from: {} must be ≥ 0 s",
                self.measure_from
            ));
        }
        if !(self.sample_interval.is_finite() && self.sample_interval > 0.0) {
            out.push(format!(
                "tester.Drum.sample_interval: {} must be > 0 s",
                self.sample_interval
            ));
        }
        if self.bins < 5 {
            out.push(format!(
                "tester.Drum.bins: {} is too few for a profile (give at least 5)",
                self.bins
            ));
        }
        if !(self.fit_fraction > 0.0 && self.fit_fraction <= 1.0) {
            out.push(format!(
                "tester.Drum.fit_fraction: {} must lie in (0, 1]",
                self.fit_fraction
            ));
        }
        if s.time.duration > 0.0 && s.time.duration <= self.measure_from {
            out.push(format!(
                "tester.Drum.measure_from: {} s is not before time.duration {} s: nothing would be measured",
                self.measure_from, s.time.duration
            ));
        }
        out
    }

    fn build(&self, app: &mut App, loaded: &LoadedScenario) -> Result<(), ScenarioError> {
        let s = &loaded.scenario;
        let d = self.geometry(s).map_err(ScenarioError)?;
        let g = s.physics.gravity.unwrap_or(Vec3::new(0.0, 0.0, -9.81));
        app.add_plugins(DrumPlugin {
            samples: DrumSamples {
                frame: DrumFrame::new(d.centre, d.axis, g),
                measure_from: self.measure_from,
                interval: self.sample_interval,
                bins: self.bins,
                fit_fraction: self.fit_fraction,
                next: self.measure_from,
                angles: Vec::new(),
                last: None,
            },
        });
        Ok(())
    }

    fn save_state(&self, world: &World) -> Fields {
        save_resource::<DrumSamples>(world, "drum")
    }

    fn restore_state(&self, world: &mut World, saved: &Fields) -> Result<(), String> {
        restore_resource::<DrumSamples>(world, saved, "drum", "the drum test")
    }

    fn report(&self, sim: &mut Simulation, out: &Path) -> anyhow::Result<TesterReport> {
        let s = sim.loaded.scenario.clone();
        let d = self.geometry(&s).map_err(anyhow::Error::msg)?;
        let g = s.physics.gravity.map_or(9.81, |g| g.length());
        let samples = sim.world().resource::<DrumSamples>().clone();
        report::write_report(&samples, &d, g, out)
    }
}
