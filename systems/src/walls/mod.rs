//! Wall bodies: analytic primitives and triangle meshes as entities with a pose, a
//! velocity, a material and the load the particles exert on them.

pub mod analytic;
pub mod kinematics;
pub mod query;
pub mod servo;
pub mod stage;

use crate::geometry::ContactMesh;
use crate::Vec3;
use analytic::AnalyticShape;
use bevy_ecs::prelude::*;
use std::sync::Arc;

/// A wall body's geometry, in the body's own frame.
#[derive(Clone, Debug)]
pub enum WallGeometry {
    /// An analytic primitive (exact and cheap).
    Analytic(AnalyticShape),
    /// A triangle mesh, queried in the body frame so a moving body's BVH is never rebuilt.
    Mesh(Arc<ContactMesh>),
}

impl WallGeometry {
    /// Upper bound of how far any point of the geometry moved between two poses, m.
    ///
    /// For a mesh: |Δtranslation| + 2 sin(θ/2) × (largest distance of a vertex from the
    /// axis of the relative rotation), so a blade turning about its own axis is charged
    /// for its radius, not for the length of its shaft.
    pub fn displacement_bound(&self, from: &Pose, to: &Pose) -> f64 {
        let shift = (to.translation - from.translation).length();
        let dq = to.rotation * from.rotation.inverse();
        let (axis, angle) = dq.to_axis_angle();
        if angle == 0.0 || !angle.is_finite() {
            return shift;
        }
        match self {
            WallGeometry::Analytic(a) => {
                // Only the surface matters: a plane turning about its normal or a cylinder
                // about its axis does not move it.
                let (p, q) = (
                    a.posed(from.translation, from.rotation),
                    a.posed(to.translation, to.rotation),
                );
                p.surface_shift(&q)
            }
            WallGeometry::Mesh(m) => {
                let axis = axis.normalize_or(Vec3::Z);
                let reach = m
                    .trimesh()
                    .vertices()
                    .iter()
                    .map(|p| {
                        let q = from.rotation * *p;
                        (q - q.dot(axis) * axis).length()
                    })
                    .fold(0.0, f64::max);
                shift + 2.0 * (0.5 * angle).sin().abs() * reach
            }
        }
    }
}

/// A wall body: its name, its index in the per-step [`WallStore`] and its geometry.
#[derive(Component, Clone, Debug)]
pub struct WallBody {
    /// Name from the scenario ("vessel", "floor", "blade").
    pub name: String,
    /// Index of this body in the per-step [`WallStore`].
    pub index: u16,
    /// The geometry in the body frame.
    pub geometry: WallGeometry,
}

/// Pose of a body: body frame → world, `x_world = rotation · x_body + translation`.
pub use kinematics::RigidPose as Pose;

/// A body's prescribed motion and the pose it starts from; the kinematics stage sets
/// the body's [`Pose`] and [`BodyVelocity`] from them in closed form each step.
#[derive(Component, Clone, Debug, PartialEq)]
pub struct KinematicMotion {
    /// The motion.
    pub motion: kinematics::Motion,
    /// Pose at t = 0.
    pub initial: Pose,
}

/// The geometry of one body for the step, ready for queries.
#[derive(Clone, Debug)]
pub enum PosedGeometry {
    /// An analytic shape already moved into world coordinates.
    Analytic(AnalyticShape),
    /// A mesh with the pose to query it through.
    Mesh(Arc<ContactMesh>, Pose),
}

impl PosedGeometry {
    /// Places body-frame geometry at `pose`.
    pub fn new(g: &WallGeometry, pose: &Pose) -> Self {
        match g {
            WallGeometry::Analytic(s) => {
                PosedGeometry::Analytic(s.posed(pose.translation, pose.rotation))
            }
            WallGeometry::Mesh(m) => PosedGeometry::Mesh(m.clone(), *pose),
        }
    }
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
    /// Geometry at the current pose.
    pub geometry: Vec<PosedGeometry>,
    /// Material index of each body.
    pub material: Vec<u16>,
    /// Velocity of each body.
    pub velocity: Vec<BodyVelocity>,
    /// Load accumulated this step.
    pub load: Vec<BodyLoad>,
    /// Pose of each body at the last neighbour build.
    pub pose_at_build: Vec<Pose>,
    /// How far each body has moved since the last neighbour build (bound), m.
    pub moved_since_build: Vec<f64>,
}

impl WallStore {
    /// Number of bodies.
    pub fn len(&self) -> usize {
        self.geometry.len()
    }

    /// Whether there are no bodies.
    pub fn is_empty(&self) -> bool {
        self.geometry.is_empty()
    }
}
