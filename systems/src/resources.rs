//! Global resources: time, gravity, domain, step flags and counters.

use crate::Vec3;
use bevy_ecs::prelude::*;
use serde::{Deserialize, Serialize};

/// Simulated time and the step counter.
#[derive(Resource, Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SimTime {
    /// Current time, s.
    pub t: f64,
    /// Time step, s.
    pub dt: f64,
    /// Steps taken.
    pub step: u64,
}

/// Gravitational acceleration, m/s².
#[derive(Resource, Clone, Copy, Debug, PartialEq)]
pub struct Gravity(pub Vec3);

/// Axis-aligned bounding box of the simulation; particles whose centre leaves it are
/// removed and counted.
#[derive(Resource, Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Domain {
    /// Lower corner, m.
    pub min: Vec3,
    /// Upper corner, m.
    pub max: Vec3,
}

impl Domain {
    /// Whether `p` lies inside (boundary included).
    pub fn contains(&self, p: Vec3) -> bool {
        p.cmpge(self.min).all() && p.cmple(self.max).all()
    }
}

/// Which integrator advances the particles.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum Integrator {
    /// The thesis's GFX first-order scheme (eq. 2.4–2.5).
    #[default]
    Gfx,
    /// Velocity Verlet (half-kick, drift, force, half-kick).
    Verlet,
}

/// Run-wide physics switches read by several systems.
#[derive(Resource, Clone, Copy, Debug, PartialEq)]
pub struct PhysicsSettings {
    /// The integrator in use.
    pub integrator: Integrator,
    /// Whether particles spin (torques integrated).
    pub spin: bool,
    /// Clamp the damped normal force at zero so it never turns attractive.
    pub clamp_normal_tension: bool,
    /// Whether cohesion acts (the neighbour search then reaches across cohesive zones).
    pub cohesion: bool,
}

impl Default for PhysicsSettings {
    fn default() -> Self {
        PhysicsSettings {
            integrator: Integrator::Gfx,
            spin: true,
            clamp_normal_tension: false,
            cohesion: false,
        }
    }
}

/// Set while forces are evaluated once before the first step (Verlet needs F(t0));
/// systems that advance time are skipped and tangential springs are not advanced.
#[derive(Resource, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Priming(pub bool);

/// Counters that outputs and the summary report.
#[derive(Resource, Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Counters {
    /// Particles removed for leaving the domain.
    pub particles_lost: u64,
    /// Neighbour-list builds.
    pub neighbour_builds: u64,
    /// Largest overlap / (Ri + Rj) seen during the run.
    pub max_overlap_ratio: f64,
    /// Largest overlap / (Ri + Rj) of the last step.
    pub step_max_overlap_ratio: f64,
}
