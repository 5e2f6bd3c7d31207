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

/// While set (during a fill), kinematic bodies hold their pose at t = 0 at rest: a blade
/// waits at its start height until the test begins (its contact velocity is zero, so a
/// waiting blade does not act as a moving surface on the particles poured around it).
#[derive(Resource, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct HoldKinematics(pub bool);

/// Moves every kinematic body to its pose at the force-evaluation time.
pub fn move_kinematic_bodies(
    time: Res<SimTime>,
    physics: Res<PhysicsSettings>,
    hold: Option<Res<HoldKinematics>>,
    mut q: Query<(&KinematicMotion, &mut Pose, &mut BodyVelocity)>,
) {
    let held = hold.is_some_and(|h| h.0);
    let t = if held {
        0.0
    } else {
        force_time(&time, &physics)
    };
    for (k, mut pose, mut v) in &mut q {
        let s = state_at(&k.motion, &k.initial, t);
        *pose = s.pose;
        *v = if held {
            BodyVelocity {
                origin: s.pose.translation,
                ..Default::default()
            }
        } else {
            BodyVelocity {
                linear: s.linear_velocity,
                angular: s.angular_velocity,
                origin: s.pose.translation,
            }
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::walls::kinematics::Motion;
    use crate::Vec3;

    /// A body turning and moving at constant velocity, after `run` with or without hold.
    fn body_after(hold: bool) -> (Pose, BodyVelocity) {
        let mut world = World::new();
        world.insert_resource(SimTime {
            t: 0.5,
            dt: 1e-3,
            step: 500,
        });
        world.insert_resource(PhysicsSettings::default());
        world.insert_resource(HoldKinematics(hold));
        let e = world
            .spawn((
                KinematicMotion {
                    motion: Motion::Constant {
                        linear: Vec3::new(0.0, 0.0, -0.01),
                        angular: Vec3::new(0.0, 0.0, 8.5),
                    },
                    initial: Pose::default(),
                },
                Pose::default(),
                BodyVelocity::default(),
            ))
            .id();
        world.run_system_cached(move_kinematic_bodies).unwrap();
        (
            *world.get::<Pose>(e).unwrap(),
            *world.get::<BodyVelocity>(e).unwrap(),
        )
    }

    #[test]
    fn a_held_body_waits_at_its_start_pose_at_rest() {
        let (pose, v) = body_after(true);
        assert_eq!(pose, Pose::default());
        assert_eq!(v.linear, Vec3::ZERO);
        assert_eq!(v.angular, Vec3::ZERO);
        // released, the same body has moved and carries its velocity
        let (pose, v) = body_after(false);
        assert!((pose.translation.z + 0.005).abs() < 1e-12);
        assert_eq!(v.angular, Vec3::new(0.0, 0.0, 8.5));
    }
}
