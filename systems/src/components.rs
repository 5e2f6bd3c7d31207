//! Components of particle entities.

use crate::Vec3;
use bevy_ecs::prelude::*;

/// Marks a particle entity; stable id across restarts and removals.
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Particle {
    /// Stable particle id (written to outputs and restart files).
    pub id: u64,
}

/// Sphere radius, m.
#[derive(Component, Clone, Copy, Debug, PartialEq)]
pub struct Radius(pub f64);

/// Mass properties of a solid sphere.
#[derive(Component, Clone, Copy, Debug, PartialEq)]
pub struct Mass {
    /// Mass, kg.
    pub mass: f64,
    /// 1 / mass.
    pub inv_mass: f64,
    /// 1 / (2/5 m R²), the inverse moment of inertia of a solid sphere.
    pub inv_inertia: f64,
}

impl Mass {
    /// Mass properties of a solid sphere of radius `r` and density `rho`.
    pub fn solid_sphere(r: f64, rho: f64) -> Self {
        let mass = rho * 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
        Mass {
            mass,
            inv_mass: 1.0 / mass,
            inv_inertia: 1.0 / (0.4 * mass * r * r),
        }
    }
}

/// Centre position, m.
#[derive(Component, Clone, Copy, Debug, PartialEq, Default)]
pub struct Position(pub Vec3);

/// Linear velocity, m/s.
#[derive(Component, Clone, Copy, Debug, PartialEq, Default)]
pub struct Velocity(pub Vec3);

/// Angular velocity (spin), rad/s.
#[derive(Component, Clone, Copy, Debug, PartialEq, Default)]
pub struct AngularVelocity(pub Vec3);

/// Total force of the current step, N.
#[derive(Component, Clone, Copy, Debug, PartialEq, Default)]
pub struct Force(pub Vec3);

/// Total torque of the current step, N·m.
#[derive(Component, Clone, Copy, Debug, PartialEq, Default)]
pub struct Torque(pub Vec3);

/// Force and torque of the previous step (the Verlet kick needs a(t) after the force
/// stage has overwritten `Force`).
#[derive(Component, Clone, Copy, Debug, PartialEq, Default)]
pub struct PreviousForce {
    /// Force, N.
    pub force: Vec3,
    /// Torque, N·m.
    pub torque: Vec3,
}

/// Index of the particle's material in the pair table.
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct MaterialId(pub u16);

/// Group / colour index (the GFX colour), for outputs and selections.
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Group(pub u16);

/// Position of the particle in the dense working copy (`ParticleStore`), set at each
/// neighbour-list build.
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Slot(pub u32);

/// Everything needed to spawn one particle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParticleSpec {
    /// Stable id.
    pub id: u64,
    /// Centre, m.
    pub position: Vec3,
    /// Velocity, m/s.
    pub velocity: Vec3,
    /// Spin, rad/s.
    pub angular_velocity: Vec3,
    /// Radius, m.
    pub radius: f64,
    /// Density, kg/m³ (mass follows from it).
    pub density: f64,
    /// Material index.
    pub material: u16,
    /// Group / colour.
    pub group: u16,
}

/// The component bundle of a particle built from its spec.
#[allow(clippy::type_complexity)]
pub fn particle_bundle(
    s: &ParticleSpec,
) -> (
    Particle,
    Radius,
    Mass,
    Position,
    Velocity,
    AngularVelocity,
    Force,
    Torque,
    PreviousForce,
    MaterialId,
    Group,
    Slot,
) {
    (
        Particle { id: s.id },
        Radius(s.radius),
        Mass::solid_sphere(s.radius, s.density),
        Position(s.position),
        Velocity(s.velocity),
        AngularVelocity(s.angular_velocity),
        Force::default(),
        Torque::default(),
        PreviousForce::default(),
        MaterialId(s.material),
        Group(s.group),
        Slot(u32::MAX),
    )
}
