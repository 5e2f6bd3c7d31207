//! The FT4 rotational shear cell (ASTM D7891; Freeman's shear-cell module): after the
//! fill (and its split), a bladed shear head — a load-controlled wall (`motion:
//! ForceServo(...)`, the engine's servo on the measured normal load) with the generated
//! `Ft4ShearHead` shape — comes down onto the bed, consolidates it at the pre-shear
//! normal stress σ_pre, then for each shear point σ_i < σ_pre:
//!
//! 1. pre-shears: turns at `rotation_rate` under σ_pre until the shear stress is steady
//!    (the mean over the last `pre_shear.window_angle` of rotation differs from the mean
//!    over the window before by at most `pre_shear.tolerance`, after `min_angle`);
//! 2. relaxes: stops turning and holds σ_i until the window's mean normal stress is within
//!    `relax.stress_tolerance` of it (after `relax.min_time`);
//! 3. shears: turns again under σ_i until the shear stress has passed its peak (the window
//!    mean has fallen `shear.tolerance` below the highest window mean) or has stayed below
//!    that peak for `shear.window_angle` of rotation (a plateau); the peak window mean is
//!    the shear point.
//!
//! Every phase also ends at its `max_angle` / `max_time`, and is then reported as not
//! ended on its criterion. The shear stress is τ = 3T/(2πR³) (the torque T resisting the
//! turn, uniform τ over the head's radius R), the normal stress σ = F/(πR²). The report
//! fits the yield locus through the shear points and draws the Mohr circles
//! ([`yield_locus`]): cohesion, unconfined yield strength, major principal stress, flow
//! function, angles of internal friction; shear_cell.csv, shear_cell_series.csv,
//! plots/shear_cell.png and the summary fields.
//!
//! The instrument turns its head at about 18°/min and holds each step for tens of
//! seconds; a simulation cannot, so the rotation rate and the criteria are reported
//! settings (the quick scenario turns at 1 rad/s, a quasi-static inertial number on its
//! coarse bed).

pub mod geometry;
pub mod plugin;
pub mod report;
pub mod yield_locus;

use super::{Fields, Tester, TesterReport};
use crate::scenario::MotionSpec;
use crate::scenario::{LoadedScenario, Scenario, ScenarioError, WallShape};
use crate::simulation::Simulation;
use bevy_app::App;
use bevy_ecs::prelude::*;
use plugin::{ShearTest, ShearTestPlugin};
use powdersim_systems::resources::SimTime;
use powdersim_systems::walls::servo::{servo_pose, ServoBody};
use powdersim_systems::walls::{Pose, WallBody};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// FT4 shear-cell settings (`tester: Some(Ft4ShearCell((head: "head")))`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ft4ShearCellSpec {
    /// Name of the shear-head wall: an `Ft4ShearHead` shape with a `ForceServo` motion
    /// pressing along (0, 0, −1).
    pub head: String,
    /// Pre-shear (consolidation) normal stress σ_pre, Pa (Freeman's example: 10 kPa).
    #[serde(default = "pre_shear_stress")]
    pub pre_shear_stress: f64,
    /// Normal stresses of the shear points, Pa, each below σ_pre (Freeman's example: 9, 6
    /// and 3 kPa; the standard 9 kPa test: 7, 6, 5, 4, 3 kPa).
    #[serde(default = "shear_stresses")]
    pub shear_stresses: Vec<f64>,
    /// The head's turning rate while it shears, rad/s (counter-clockwise seen from above).
    #[serde(default = "rotation_rate")]
    pub rotation_rate: f64,
    /// The first consolidation at σ_pre, before the head turns.
    #[serde(default)]
    pub consolidation: StressHold,
    /// The hold at σ_i before each shear.
    #[serde(default)]
    pub relax: StressHold,
    /// When a pre-shear is steady.
    #[serde(default = "pre_shear_phase")]
    pub pre_shear: TurnPhase,
    /// When a shear has passed its peak.
    #[serde(default = "shear_phase")]
    pub shear: TurnPhase,
    /// Interval over which the load and torque are averaged into one sample, s.
    #[serde(default = "sample_interval")]
    pub sample_interval: f64,
    /// Put the head into the bed before the test: lowered until its plate sits on the
    /// bed's surface, the particles its vanes would then overlap removed. The
    /// instrument's vanes enter a powder whose particles are far smaller than they are;
    /// a DEM bed of particles about the vanes' size holds them up on its top layer (a
    /// cohesive bed does, and the test then shears the head's contact with that layer,
    /// not the bed). `false`: the head comes down from its scenario pose under the servo.
    #[serde(default = "yes")]
    pub insert_head: bool,
}

fn yes() -> bool {
    true
}

/// A hold at a normal stress without turning: ends after `min_time` once the mean stress
/// over the last `window` is within `stress_tolerance` of the target, or at `max_time`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StressHold {
    /// Shortest hold, s.
    pub min_time: f64,
    /// Longest hold, s.
    pub max_time: f64,
    /// Window of the mean, s.
    pub window: f64,
    /// Largest deviation of the mean from the target, as a fraction.
    pub stress_tolerance: f64,
}

impl Default for StressHold {
    fn default() -> Self {
        StressHold {
            min_time: 0.02,
            max_time: 0.5,
            window: 0.01,
            stress_tolerance: 0.03,
        }
    }
}

/// A turning phase's end (see the module doc), in radians of rotation.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TurnPhase {
    /// Smallest rotation before the criterion is tried, rad.
    pub min_angle: f64,
    /// Largest rotation (the phase then ends, not on its criterion), rad.
    pub max_angle: f64,
    /// Window of the means, rad of rotation.
    pub window_angle: f64,
    /// Pre-shear: the largest relative change between two windows' means; shear: the
    /// relative fall below the peak that marks failure.
    pub tolerance: f64,
}

fn pre_shear_phase() -> TurnPhase {
    TurnPhase {
        min_angle: 0.2,
        max_angle: 1.5,
        window_angle: 0.1,
        tolerance: 0.05,
    }
}

fn shear_phase() -> TurnPhase {
    TurnPhase {
        min_angle: 0.05,
        max_angle: 0.8,
        window_angle: 0.1,
        tolerance: 0.05,
    }
}

fn pre_shear_stress() -> f64 {
    10_000.0
}

fn shear_stresses() -> Vec<f64> {
    vec![9000.0, 6000.0, 3000.0]
}

fn rotation_rate() -> f64 {
    1.0
}

fn sample_interval() -> f64 {
    1e-3
}

impl Ft4ShearCellSpec {
    fn validate_stresses(&self, field: &str, out: &mut Vec<String>) {
        let pre = self.pre_shear_stress;
        if !(pre.is_finite() && pre > 0.0) {
            out.push(format!(
                "{field}.pre_shear_stress: must be a positive stress in Pa (Freeman: 10000), got {pre}"
            ));
        }
        let bad_point = self
            .shear_stresses
            .iter()
            .any(|s| !(s.is_finite() && *s > 0.0 && *s < pre));
        if self.shear_stresses.len() < 2 || bad_point {
            out.push(format!(
                "{field}.shear_stresses: needs at least two positive stresses in Pa, each below pre_shear_stress ({pre} Pa), for the yield locus (Freeman: [9000, 6000, 3000]); got {:?}",
                self.shear_stresses
            ));
        }
    }

    fn validate_phases(&self, field: &str, out: &mut Vec<String>) {
        let mut positive = vec![
            ("rotation_rate".to_string(), self.rotation_rate),
            ("sample_interval".to_string(), self.sample_interval),
        ];
        for (name, h) in [
            ("consolidation", &self.consolidation),
            ("relax", &self.relax),
        ] {
            positive.push((format!("{name}.min_time"), h.min_time));
            positive.push((format!("{name}.max_time"), h.max_time));
            positive.push((format!("{name}.window"), h.window));
            positive.push((format!("{name}.stress_tolerance"), h.stress_tolerance));
            if h.max_time < h.min_time || h.window > h.max_time {
                out.push(format!(
                    "{field}.{name}: needs min_time ≤ max_time and window ≤ max_time (got min {}, max {}, window {})",
                    h.min_time, h.max_time, h.window
                ));
            }
            if self.sample_interval > h.window / 3.0 {
                out.push(format!(
                    "{field}.sample_interval: {} s leaves fewer than 3 samples in {name}.window ({} s): make it smaller",
                    self.sample_interval, h.window
                ));
            }
        }
        for (name, p) in [("pre_shear", &self.pre_shear), ("shear", &self.shear)] {
            positive.push((format!("{name}.min_angle"), p.min_angle));
            positive.push((format!("{name}.max_angle"), p.max_angle));
            positive.push((format!("{name}.window_angle"), p.window_angle));
            positive.push((format!("{name}.tolerance"), p.tolerance));
            if p.max_angle < p.min_angle || p.window_angle > p.max_angle {
                out.push(format!(
                    "{field}.{name}: needs min_angle ≤ max_angle and window_angle ≤ max_angle (rad; got min {}, max {}, window {})",
                    p.min_angle, p.max_angle, p.window_angle
                ));
            }
            let per_sample = self.rotation_rate * self.sample_interval;
            if per_sample > 0.0 && p.window_angle < 3.0 * per_sample {
                out.push(format!(
                    "{field}.{name}.window_angle: {} rad holds fewer than 3 samples at rotation_rate {} rad/s and sample_interval {} s: make it larger or the interval smaller",
                    p.window_angle, self.rotation_rate, self.sample_interval
                ));
            }
        }
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                out.push(format!("{field}.{name}: must be > 0, got {v}"));
            }
        }
    }
}

/// Lowers the head (its servo's travel) until the plate's underside is at the bed's
/// surface and removes the particles the head then overlaps; returns how many.
fn insert_head(sim: &mut Simulation) -> usize {
    let Some(surface) = sim.bed_surface() else {
        return 0;
    };
    let Some(index) = sim.world().get_resource::<ShearTest>().map(|t| t.head) else {
        return 0;
    };
    let w = sim.world();
    let mut q = w.query::<(&WallBody, &mut ServoBody, &mut Pose)>();
    let Some((_, mut servo, mut pose)) = q.iter_mut(w).find(|(b, _, _)| b.index == index) else {
        return 0;
    };
    let d = servo.servo.unit_direction();
    // the plate's underside is the body origin
    let travel = (surface - servo.initial.translation.z) / d.z;
    if travel <= 0.0 {
        return 0; // already at or below the surface
    }
    servo.state.travel = travel;
    *pose = servo_pose(&servo.initial, d, travel, servo.state.rotation);
    let at = *pose;
    sim.remove_particles_taken_by(index, &at)
}

impl Tester for Ft4ShearCellSpec {
    fn headline_fields(&self) -> &'static [&'static str] {
        &[
            "shear_cell_ffc",
            "shear_cell_cohesion_kPa",
            "shear_cell_angle_of_internal_friction_deg",
            "shear_cell_uys_kPa",
            "shear_cell_mps_kPa",
        ]
    }

    fn validate(&self, s: &Scenario) -> Vec<String> {
        let mut out = Vec::new();
        let field = "tester.Ft4ShearCell";
        match s.walls.iter().find(|w| w.name == self.head) {
            None => out.push(super::no_such_wall(s, &format!("{field}.head"), &self.head)),
            Some(w) => {
                let down = powdersim_systems::Vec3::NEG_Z;
                match &w.motion {
                    MotionSpec::ForceServo(servo)
                        if servo.unit_direction().dot(down) > 1.0 - 1e-9 => {}
                    _ => out.push(format!(
                        "{field}.head: wall {:?} must have motion ForceServo((direction: (0.0, 0.0, -1.0), gain: ..., max_speed: ...)) (the normal load is servo-controlled)",
                        w.name
                    )),
                }
                if !matches!(w.shape, WallShape::Ft4ShearHead(_)) || w.pose.angle != 0.0 {
                    out.push(format!(
                        "{field}.head: wall {:?} must have shape Ft4ShearHead((...)) and no pose rotation (the head turns about the vessel's axis)",
                        w.name
                    ));
                }
            }
        }
        self.validate_stresses(field, &mut out);
        self.validate_phases(field, &mut out);
        out
    }

    fn build(&self, app: &mut App, loaded: &LoadedScenario) -> Result<(), ScenarioError> {
        let s = &loaded.scenario;
        let Some((i, body)) = super::named_wall(s, &self.head) else {
            return Ok(());
        };
        let w = &s.walls[i];
        let WallShape::Ft4ShearHead(head) = &w.shape else {
            return Ok(());
        };
        let tip = w.pose.translation.z - head.vane_height;
        app.add_plugins(ShearTestPlugin {
            test: ShearTest::new(body, head.radius(), self.clone(), tip),
        });
        Ok(())
    }

    fn main_run_starts(&self, sim: &mut Simulation) {
        let fresh = sim.world().resource::<SimTime>().t == 0.0; // not a resumed run
        let removed = if fresh && self.insert_head {
            insert_head(sim)
        } else {
            0
        };
        let top = sim.bed_top();
        let mass = sim.particle_mass();
        if let Some(mut t) = sim.world().get_resource_mut::<ShearTest>() {
            t.start(top, mass);
            t.removed_by_insertion = removed;
        }
    }

    fn tool_in_bed(&self, world: &World) -> bool {
        world
            .get_resource::<ShearTest>()
            .is_some_and(|t| t.series.iter().any(|s| s.normal_stress > 0.0))
    }

    fn finished(&self, world: &World) -> bool {
        world.get_resource::<ShearTest>().is_some_and(|t| t.done)
    }

    fn save_state(&self, world: &World) -> Fields {
        super::save_resource::<ShearTest>(world, "shear_test")
    }

    fn restore_state(&self, world: &mut World, saved: &Fields) -> Result<(), String> {
        super::restore_resource::<ShearTest>(world, saved, "shear_test", "the shear-cell test")
    }

    fn report(&self, sim: &mut Simulation, out: &Path) -> anyhow::Result<TesterReport> {
        let Some(test) = sim.world().get_resource::<ShearTest>().cloned() else {
            return Ok(TesterReport::default());
        };
        report::write_report(&test, out)
    }
}
