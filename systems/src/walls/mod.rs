//! Wall bodies: analytic primitives (and, later, triangle meshes) as entities with a
//! pose, a velocity, a material and the load the particles exert on them.

pub mod analytic;
pub mod kinematics;

use crate::Vec3;
use analytic::AnalyticShape;
use bevy_ecs::prelude::*;

/// A wall body's geometry in world coordinates at the current time.
#[derive(Component, Clone, Debug)]
pub struct WallBody {
    /// Name from the scenario ("vessel", "floor", "blade").
    pub name: String,
    /// Index of this body in the per-step [`WallStore`].
    pub index: u16,
    /// The shape.
    pub shape: AnalyticShape,
}

/// Rigid-body velocity of a wall: linear velocity and angular velocity about `origin`.
#[derive(Component, Clone, Copy, Debug, Default, PartialEq)]
pub struct BodyVelocity {
    /// Linear velocity of `origin`, m/s.
    pub linear: Vec3,
    /// Angular velocity, rad/s.
    pub angular: Vec3,
    /// Point the body rotates about, m.
    pub origin: Vec3,
}

impl BodyVelocity {
    /// Velocity of the body's material point at `p`.
    #[inline]
    pub fn at(&self, p: Vec3) -> Vec3 {
        self.linear + self.angular.cross(p - self.origin)
    }
}

/// Force and torque the particles exert on a body in the last step.
#[derive(Component, Clone, Copy, Debug, Default, PartialEq)]
pub struct BodyLoad {
    /// Total force on the body, N.
    pub force: Vec3,
    /// Total torque on the body about its velocity origin, N·m.
    pub torque: Vec3,
    /// Power the body delivers to the particles, −(F·v + T·ω), W.
    pub power: f64,
}

/// Per-step dense copy of every wall body, indexed by [`WallBody::index`].
#[derive(Resource, Clone, Debug, Default)]
pub struct WallStore {
    /// Shapes in world coordinates.
    pub shapes: Vec<AnalyticShape>,
    /// Material index of each body.
    pub material: Vec<u16>,
    /// Velocity of each body.
    pub velocity: Vec<BodyVelocity>,
    /// Load accumulated this step.
    pub load: Vec<BodyLoad>,
    /// How far each body has moved since the last neighbour build (bound), m.
    pub moved_since_build: Vec<f64>,
}

impl WallStore {
    /// Number of bodies.
    pub fn len(&self) -> usize {
        self.shapes.len()
    }

    /// Whether there are no bodies.
    pub fn is_empty(&self) -> bool {
        self.shapes.is_empty()
    }
}
