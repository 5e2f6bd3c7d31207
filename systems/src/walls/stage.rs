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

/// While set (during a fill), kinematic bodies hold their pose at t = 0: a blade waits
/// at its start height until the test begins.
#[derive(Resource, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct HoldKinematics(pub bool);

/// Moves every kinematic body to its pose at the force-evaluation time.
pub fn move_kinematic_bodies(
    time: Res<SimTime>,
    physics: Res<PhysicsSettings>,
    hold: Option<Res<HoldKinematics>>,
    mut q: Query<(&KinematicMotion, &mut Pose, &mut BodyVelocity)>,
) {
    let t = if hold.is_some_and(|h| h.0) {
        0.0
    } else {
        force_time(&time, &physics)
    };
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
