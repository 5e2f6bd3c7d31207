//! The kinematics stage: bodies with a prescribed motion get their pose and velocity at
//! the time their contact forces are evaluated, in closed form (no drift over millions
//! of steps).

use super::kinematics::state_at;
use super::{BodyVelocity, KinematicMotion, Pose};
use crate::resources::{Integrator, PhysicsSettings, SimTime};
use bevy_ecs::prelude::*;

/// Time at which the step's forces are evaluated: the current time under gfx (forces
/// at x(t)), the end of the step under Verlet (forces after the drift, at x(t + dt)).
pub fn force_time(time: &SimTime, physics: &PhysicsSettings) -> f64 {
    match physics.integrator {
        Integrator::Gfx => time.t,
        Integrator::Verlet => time.t + time.dt,
    }
}

/// Moves every kinematic body to its pose at the force-evaluation time.
pub fn move_kinematic_bodies(
    time: Res<SimTime>,
    physics: Res<PhysicsSettings>,
    mut q: Query<(&KinematicMotion, &mut Pose, &mut BodyVelocity)>,
) {
    let t = force_time(&time, &physics);
    for (k, mut pose, mut v) in &mut q {
        let s = state_at(&k.motion, &k.initial, t);
        *pose = s.pose;
        *v = BodyVelocity {
            linear: s.linear_velocity,
            angular: s.angular_velocity,
            origin: s.pose.translation,
        };
    }
}
