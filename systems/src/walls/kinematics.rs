//! Prescribed rigid-body motion of wall bodies, evaluated in closed form.
//!
//! A [`Motion`] says how a body moves; [`state_at`] gives its exact pose and velocities at
//! any time `t` straight from the motion's parameters (no time stepping), so nothing
//! accumulates over millions of DEM steps. Pure functions, SI units (m, s, rad).
//!
//! A motion defined outside the engine (a tester's tool path, such as the FT4 blade's
//! helix) is a [`MotionLaw`] behind [`Motion::Prescribed`]; the engine knows no tester.

use crate::Vec3;
use glam::DQuat;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Relative tolerance on the length of an axis that must be a unit vector.
pub const UNIT_AXIS_TOLERANCE: f64 = 1e-9;

/// A rigid placement: a point `x` of the body frame sits at `translation + rotation·x`.
#[derive(
    bevy_ecs::prelude::Component, Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize,
)]
pub struct RigidPose {
    /// Position of the body origin in world coordinates, m.
    pub translation: Vec3,
    /// Orientation of the body frame (unit quaternion).
    pub rotation: DQuat,
}

impl RigidPose {
    /// The identity pose (origin at the world origin, no rotation).
    pub const IDENTITY: Self = Self {
        translation: Vec3::ZERO,
        rotation: DQuat::IDENTITY,
    };

    /// A pose from a translation and a rotation.
    pub fn new(translation: Vec3, rotation: DQuat) -> Self {
        Self {
            translation,
            rotation,
        }
    }

    /// A pure translation.
    pub fn from_translation(translation: Vec3) -> Self {
        Self::new(translation, DQuat::IDENTITY)
    }

    /// Maps a body-frame point to world coordinates.
    #[inline]
    pub fn transform_point(&self, p: Vec3) -> Vec3 {
        self.translation + self.rotation * p
    }

    /// Maps a world point to body-frame coordinates.
    #[inline]
    pub fn inverse_transform_point(&self, p: Vec3) -> Vec3 {
        self.rotation.inverse() * (p - self.translation)
    }

    /// Rotates a body-frame vector (direction, not position) into world coordinates.
    #[inline]
    pub fn transform_vector(&self, v: Vec3) -> Vec3 {
        self.rotation * v
    }

    /// Rotates a world vector (direction, not position) into body-frame coordinates.
    #[inline]
    pub fn inverse_transform_vector(&self, v: Vec3) -> Vec3 {
        self.rotation.inverse() * v
    }
}

/// Pose and velocities of a rigid body at one instant.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct BodyState {
    /// Where the body is.
    pub pose: RigidPose,
    /// Velocity of the pose origin (`pose.translation`), m/s.
    pub linear_velocity: Vec3,
    /// Angular velocity in world coordinates, rad/s.
    pub angular_velocity: Vec3,
}

impl BodyState {
    /// Velocity of the body's material point at world position `p`: v + ω × (p − origin).
    #[inline]
    pub fn velocity_at(&self, p: Vec3) -> Vec3 {
        self.linear_velocity + self.angular_velocity.cross(p - self.pose.translation)
    }
}

/// One stage of a [`Motion::Phases`] programme: constant velocities for a time.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Phase {
    /// How long the phase lasts, s (≥ 0).
    pub duration: f64,
    /// Velocity of the body origin during the phase, m/s.
    pub linear: Vec3,
    /// Angular velocity about the (moving) body origin during the phase, rad/s.
    pub angular: Vec3,
}

impl Phase {
    /// A phase that holds still for `duration` seconds.
    pub fn dwell(duration: f64) -> Self {
        Self {
            duration,
            linear: Vec3::ZERO,
            angular: Vec3::ZERO,
        }
    }

    /// The same phase with both velocities negated (retraces this phase's path).
    pub fn reversed(&self) -> Self {
        Self {
            duration: self.duration,
            linear: -self.linear,
            angular: -self.angular,
        }
    }
}

/// A prescribed rigid-body motion.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub enum Motion {
    /// The body never moves.
    #[default]
    Fixed,
    /// Constant velocities forever; the rotation is about the body origin, which itself
    /// moves with `linear`.
    Constant {
        /// Velocity of the body origin, m/s.
        linear: Vec3,
        /// Angular velocity about the body origin, rad/s.
        angular: Vec3,
    },
    /// Constant-velocity phases run one after another from t = 0; still before t = 0
    /// and after the last phase.
    Phases(Vec<Phase>),
    /// A closed-form motion defined outside the engine (a tester's tool path, e.g. the
    /// FT4 blade's helix); not written to files (the scenario keeps its own form).
    #[serde(skip)]
    Prescribed(PrescribedMotion),
    /// Load-controlled: the body travels along a direction at the speed a servo on its
    /// measured load sets (a piston, a shear head's normal load; see
    /// [`super::servo`]); at rest at its initial pose until it is driven.
    ForceServo(super::servo::ForceServo),
}

impl Motion {
    /// Checks the motion's numbers; the error says what is wrong.
    pub fn validate(&self) -> Result<(), String> {
        match self {
            Motion::Fixed => Ok(()),
            Motion::Constant { linear, angular } => {
                check_finite_vec("constant linear velocity", *linear)?;
                check_finite_vec("constant angular velocity", *angular)
            }
            Motion::Phases(phases) => {
                for (i, p) in phases.iter().enumerate() {
                    if !(p.duration.is_finite() && p.duration >= 0.0) {
                        return Err(format!(
                            "phase {i}: duration must be finite and >= 0 s, got {}",
                            p.duration
                        ));
                    }
                    check_finite_vec(&format!("phase {i} linear velocity"), p.linear)?;
                    check_finite_vec(&format!("phase {i} angular velocity"), p.angular)?;
                }
                Ok(())
            }
            Motion::Prescribed(m) => m.0.validate(),
            Motion::ForceServo(s) => s.validate(),
        }
    }
}

/// A prescribed motion in closed form, defined outside the engine (a tester's): the
/// engine asks it for the body's pose and velocities at any time.
pub trait MotionLaw: std::fmt::Debug + Send + Sync {
    /// Checks the motion's numbers; the error says what is wrong.
    fn validate(&self) -> Result<(), String>;
    /// Pose and velocities at time `t` of a body whose pose at rest is `initial`
    /// (called only once [`MotionLaw::validate`] passed, with a time that is not NaN).
    fn state_at(&self, initial: &RigidPose, t: f64) -> BodyState;
    /// The (linear, angular) velocities it moves at, for the step-size checks.
    fn velocities(&self) -> Vec<(Vec3, Vec3)>;
}

/// A [`MotionLaw`] as a [`Motion`] holds it (shared; equal when it is the same law).
#[derive(Clone, Debug)]
pub struct PrescribedMotion(pub Arc<dyn MotionLaw>);

impl PartialEq for PrescribedMotion {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.0, &other.0)
    }
}

/// Errors unless every component of `v` is finite.
fn check_finite_vec(what: &str, v: Vec3) -> Result<(), String> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(format!("{what} must be finite, got {v}"))
    }
}

/// The pose reached from `pose` after moving at constant velocities for `tau` seconds
/// (rotation about the moving origin).
pub fn advance(pose: &RigidPose, linear: Vec3, angular: Vec3, tau: f64) -> RigidPose {
    RigidPose {
        translation: pose.translation + linear * tau,
        rotation: (DQuat::from_scaled_axis(angular * tau) * pose.rotation).normalize(),
    }
}

/// A body at rest at `pose`.
pub fn at_rest(pose: RigidPose) -> BodyState {
    BodyState {
        pose,
        linear_velocity: Vec3::ZERO,
        angular_velocity: Vec3::ZERO,
    }
}

/// Exact pose and velocities at time `t` (s) of a body that starts at `initial` at t = 0,
/// or the error from [`Motion::validate`].
pub fn try_state_at(motion: &Motion, initial: &RigidPose, t: f64) -> Result<BodyState, String> {
    motion.validate()?;
    if t.is_nan() {
        return Err("time must not be NaN".to_string());
    }
    Ok(state_unchecked(motion, initial, t))
}

/// Exact pose and velocities at time `t` (s) of a body that starts at `initial` at t = 0.
/// Closed form, so no error accumulates. A motion that fails [`Motion::validate`] (or a
/// NaN time) never panics: the body is held at `initial` with zero velocities — use
/// [`try_state_at`] to get the error instead.
pub fn state_at(motion: &Motion, initial: &RigidPose, t: f64) -> BodyState {
    try_state_at(motion, initial, t).unwrap_or_else(|_| at_rest(*initial))
}

/// [`state_at`] for a motion already validated and a non-NaN time.
fn state_unchecked(motion: &Motion, initial: &RigidPose, t: f64) -> BodyState {
    match motion {
        Motion::Fixed => at_rest(*initial),
        Motion::Constant { linear, angular } => BodyState {
            pose: advance(initial, *linear, *angular, t),
            linear_velocity: *linear,
            angular_velocity: *angular,
        },
        Motion::Phases(phases) => {
            if t < 0.0 {
                return at_rest(*initial);
            }
            let mut pose = *initial;
            let mut elapsed = 0.0;
            for p in phases {
                if t < elapsed + p.duration {
                    return BodyState {
                        pose: advance(&pose, p.linear, p.angular, t - elapsed),
                        linear_velocity: p.linear,
                        angular_velocity: p.angular,
                    };
                }
                pose = advance(&pose, p.linear, p.angular, p.duration);
                elapsed += p.duration;
            }
            at_rest(pose)
        }
        Motion::Prescribed(m) => m.0.state_at(initial, t),
        // driven step by step from its load (walls::servo), not in closed form
        Motion::ForceServo(_) => at_rest(*initial),
    }
}

/// Upper bound (m) of how far any point within `body_radius` of the body origin moved
/// between poses `a` and `b`: |Δtranslation| + relative rotation angle × body_radius.
/// It bounds the net displacement, not the path length; a negative or NaN radius counts
/// as 0.
pub fn max_displacement(a: &RigidPose, b: &RigidPose, body_radius: f64) -> f64 {
    let radius = if body_radius > 0.0 { body_radius } else { 0.0 };
    let rel = b.rotation * a.rotation.inverse();
    // Angle in [0, π] (the shorter way round, as q and −q are the same rotation).
    let angle = 2.0 * rel.xyz().length().atan2(rel.w.abs());
    (b.translation - a.translation).length() + angle * radius
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn kinematics_pose_round_trips_and_default_is_identity() {
        assert_eq!(RigidPose::default(), RigidPose::IDENTITY);
        let pose = RigidPose::new(
            Vec3::new(1.0, -2.0, 0.5),
            DQuat::from_scaled_axis(Vec3::new(0.3, -1.1, 0.7)),
        );
        let p = Vec3::new(0.2, 0.4, -0.9);
        assert!((pose.inverse_transform_point(pose.transform_point(p)) - p).length() < 1e-14);
        assert!((pose.transform_vector(pose.inverse_transform_vector(p)) - p).length() < 1e-14);
        // A vector does not feel the translation.
        assert!(
            (pose.transform_point(p) - pose.translation - pose.transform_vector(p)).length()
                < 1e-14
        );
        let quarter = RigidPose::new(
            Vec3::new(0.0, 0.0, 1.0),
            DQuat::from_rotation_z(std::f64::consts::FRAC_PI_2),
        );
        assert!((quarter.transform_point(Vec3::X) - Vec3::new(0.0, 1.0, 1.0)).length() < 1e-15);
    }

    #[test]
    fn kinematics_constant_rotation_after_a_million_steps_is_exact() {
        let dt = 2e-6;
        let steps = 1_000_000u64;
        let w = 8.5106382;
        let motion = Motion::Constant {
            linear: Vec3::new(0.0, 0.0, -0.01),
            angular: Vec3::new(0.0, 0.0, w),
        };
        let initial = RigidPose::from_translation(Vec3::new(0.0, 0.0, 0.05));
        let t = steps as f64 * dt;
        let s = state_at(&motion, &initial, t);
        let theta = w * t;
        let x = s.pose.transform_vector(Vec3::X);
        assert!((x - Vec3::new(theta.cos(), theta.sin(), 0.0)).length() < 1e-12);
        assert!((s.pose.translation.z - (0.05 - 0.01 * t)).abs() < 1e-15);
        // Incremental composition of a million small rotations, for comparison.
        let step = DQuat::from_scaled_axis(Vec3::new(0.0, 0.0, w * dt));
        let mut q = DQuat::IDENTITY;
        for _ in 0..steps {
            q = step * q;
        }
        let drift = (q * Vec3::X - Vec3::new(theta.cos(), theta.sin(), 0.0)).length();
        let closed = (x - Vec3::new(theta.cos(), theta.sin(), 0.0)).length();
        assert!(
            closed <= drift.max(1e-15),
            "closed {closed} vs stepped {drift}"
        );
        // Evaluating at the same t twice gives the same state.
        assert_eq!(s, state_at(&motion, &initial, t));
    }

    #[test]
    fn kinematics_phases_switch_and_hold() {
        let down = Phase {
            duration: 2.0,
            linear: Vec3::new(0.0, 0.0, -0.01),
            angular: Vec3::new(0.0, 0.0, 3.0),
        };
        let motion = Motion::Phases(vec![down, Phase::dwell(1.0), down.reversed()]);
        let initial = RigidPose::from_translation(Vec3::new(0.0, 0.0, 0.05));
        let before = state_at(&motion, &initial, -0.5);
        assert_eq!(before.pose, initial);
        assert_eq!(before.linear_velocity, Vec3::ZERO);
        let s1 = state_at(&motion, &initial, 1.0);
        assert_eq!(s1.linear_velocity, down.linear);
        assert!((s1.pose.translation.z - 0.04).abs() < 1e-15);
        let dwell = state_at(&motion, &initial, 2.5);
        assert_eq!(dwell.linear_velocity, Vec3::ZERO);
        assert_eq!(dwell.angular_velocity, Vec3::ZERO);
        assert!((dwell.pose.translation.z - 0.03).abs() < 1e-15);
        assert_eq!(dwell.pose, state_at(&motion, &initial, 2.0).pose);
        let rev = state_at(&motion, &initial, 4.0);
        assert_eq!(rev.linear_velocity, -down.linear);
        assert_eq!(rev.angular_velocity, -down.angular);
        assert!((rev.pose.translation.z - 0.04).abs() < 1e-15);
        let end = state_at(&motion, &initial, 5.0);
        assert!(max_displacement(&end.pose, &initial, 0.02) < 1e-14);
        assert_eq!(end.linear_velocity, Vec3::ZERO);
        assert_eq!(state_at(&motion, &initial, 50.0), end);
        // An empty programme holds still.
        let empty = state_at(&Motion::Phases(vec![]), &initial, 1.0);
        assert_eq!(empty.pose, initial);
    }

    #[test]
    fn kinematics_velocity_at_rotating_body() {
        let w = Vec3::new(0.2, -0.5, 3.0);
        let motion = Motion::Constant {
            linear: Vec3::ZERO,
            angular: w,
        };
        let initial = RigidPose::from_translation(Vec3::new(1.0, 2.0, 3.0));
        let s = state_at(&motion, &initial, 0.7);
        let r = Vec3::new(0.3, -0.1, 0.4);
        assert!((s.velocity_at(s.pose.translation + r) - w.cross(r)).length() < 1e-15);
        assert_eq!(s.velocity_at(s.pose.translation), Vec3::ZERO);
        // Matches a central difference of the material point's path.
        let body_point = s.pose.inverse_transform_point(s.pose.translation + r);
        let h = 1e-6;
        let p_plus = state_at(&motion, &initial, 0.7 + h)
            .pose
            .transform_point(body_point);
        let p_minus = state_at(&motion, &initial, 0.7 - h)
            .pose
            .transform_point(body_point);
        let fd = (p_plus - p_minus) / (2.0 * h);
        assert!((fd - w.cross(r)).length() < 1e-8);
        assert_eq!(state_at(&Motion::Fixed, &initial, 3.0).pose, initial);
    }

    #[test]
    fn kinematics_max_displacement_bounds_sampled_points() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let radius = 0.02;
        for _ in 0..200 {
            let mut v = || {
                Vec3::new(
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                )
            };
            let a = RigidPose::new(v() * 0.01, DQuat::from_scaled_axis(v() * 3.0));
            let b = RigidPose::new(v() * 0.01, DQuat::from_scaled_axis(v() * 3.0));
            let bound = max_displacement(&a, &b, radius);
            for _ in 0..50 {
                let mut x = v();
                if x.length() > 1.0 {
                    x = x.normalize();
                }
                let x = x * radius;
                let moved = (b.transform_point(x) - a.transform_point(x)).length();
                assert!(moved <= bound + 1e-15, "{moved} > {bound}");
            }
        }
        // Pure translation is exact; a half-turn about z moves a rim point 2r ≤ π r.
        let a = RigidPose::IDENTITY;
        let b = RigidPose::from_translation(Vec3::new(0.0, 3.0, 4.0));
        assert!((max_displacement(&a, &b, 1.0) - 5.0).abs() < 1e-15);
        let c = RigidPose::new(Vec3::ZERO, DQuat::from_rotation_z(std::f64::consts::PI));
        assert!((max_displacement(&a, &c, 1.0) - std::f64::consts::PI).abs() < 1e-12);
        assert_eq!(max_displacement(&a, &c, -1.0), 0.0);
    }

    #[test]
    fn kinematics_bad_input_gives_errors_not_panics() {
        let bad_phase = Motion::Phases(vec![Phase::dwell(-1.0)]);
        assert!(bad_phase.validate().unwrap_err().contains("duration"));
        let bad_const = Motion::Constant {
            linear: Vec3::new(f64::INFINITY, 0.0, 0.0),
            angular: Vec3::ZERO,
        };
        assert!(bad_const.validate().unwrap_err().contains("finite"));
        assert!(try_state_at(&Motion::Fixed, &RigidPose::IDENTITY, f64::NAN).is_err());
        assert!(Motion::Fixed.validate().is_ok());
    }
}
