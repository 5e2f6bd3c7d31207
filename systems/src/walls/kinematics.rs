//! Prescribed rigid-body motion of wall bodies, evaluated in closed form.
//!
//! A [`Motion`] says how a body moves; [`state_at`] gives its exact pose and velocities at
//! any time `t` straight from the motion's parameters (no time stepping), so nothing
//! accumulates over millions of DEM steps. Pure functions, SI units (m, s, rad).
//!
//! The FT4 blade ([`Motion::Ft4Helix`]) follows the thesis, ch. 3: the blade turns at
//! ω = tip_speed / blade_radius (100 mm/s over 11.75 mm = 8.5106 rad/s) and descends at
//! tip_speed·sin α (8.7156 mm/s for α = 5°). An exact helix of angle α at radius r would
//! advance ω·r·tan α per second instead ([`exact_helix_axial_speed`]), 1/cos α − 1 ≈ 0.38 %
//! faster at 5°.

use crate::Vec3;
use glam::DQuat;
use serde::{Deserialize, Serialize};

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

/// Which way the FT4 blade travels along its axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum HelixDirection {
    /// Height decreases; ω = +ω·axis (counter-clockwise seen from above along +axis).
    Down,
    /// Height increases; ω = −ω·axis: the same helix, reversed.
    Up,
}

/// The default blade axis, +z.
fn default_axis() -> Vec3 {
    Vec3::Z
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
    /// The FT4 blade's helical traverse (thesis ch. 3): rotation at ω = tip_speed /
    /// blade_radius about `axis`, axial speed tip_speed·sin(helix_angle), from
    /// `start_height` to `stop_height` (the body origin's coordinate along `axis`),
    /// starting at t = 0 and stopping there. Down turns with ω along +axis
    /// (counter-clockwise seen from above) so the blade screws into the powder; Up
    /// reverses both. The blade geometry's twist must match this sense.
    Ft4Helix {
        /// Blade tip speed, m/s (FT4: 0.1).
        tip_speed: f64,
        /// Helix angle, rad, in (0, π/2) (FT4: 5°).
        helix_angle: f64,
        /// Blade radius, m (FT4: 11.75 mm).
        blade_radius: f64,
        /// Down (height decreasing) or Up (increasing).
        direction: HelixDirection,
        /// Height of the body origin along `axis` at t ≤ 0, m.
        start_height: f64,
        /// Height at which the blade stops, m.
        stop_height: f64,
        /// Unit rotation axis, pointing "up" (default +z).
        #[serde(default = "default_axis")]
        axis: Vec3,
    },
    /// An FT4 test programme: conditioning, downward and upward tests one after another
    /// (see [`crate::ft4::programme`]).
    Ft4Programme(crate::ft4::programme::Ft4Programme),
}

impl Motion {
    /// The thesis's FT4 blade motion (tip 100 mm/s, 5°, r = 11.75 mm, axis +z).
    pub fn ft4_thesis(direction: HelixDirection, start_height: f64, stop_height: f64) -> Self {
        Motion::Ft4Helix {
            tip_speed: 0.1,
            helix_angle: 5f64.to_radians(),
            blade_radius: 0.01175,
            direction,
            start_height,
            stop_height,
            axis: Vec3::Z,
        }
    }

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
            Motion::Ft4Helix {
                tip_speed,
                helix_angle,
                blade_radius,
                direction,
                start_height,
                stop_height,
                axis,
            } => validate_helix(
                *tip_speed,
                *helix_angle,
                *blade_radius,
                *direction,
                (*start_height, *stop_height),
                *axis,
            ),
            Motion::Ft4Programme(p) => p.validate().map_err(|e| format!("Ft4Programme: {e}")),
        }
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

/// Checks FT4 helix parameters; `heights` is (start, stop) in m. The error says what is wrong.
pub fn validate_helix(
    tip_speed: f64,
    helix_angle: f64,
    blade_radius: f64,
    direction: HelixDirection,
    heights: (f64, f64),
    axis: Vec3,
) -> Result<(), String> {
    let (start, stop) = heights;
    if !(tip_speed.is_finite() && tip_speed > 0.0) {
        return Err(format!(
            "helix tip speed must be finite and > 0 m/s, got {tip_speed}"
        ));
    }
    if !(helix_angle.is_finite() && helix_angle > 0.0 && helix_angle < std::f64::consts::FRAC_PI_2)
    {
        return Err(format!(
            "helix angle must lie strictly between 0 and π/2 rad, got {helix_angle} rad"
        ));
    }
    if !(blade_radius.is_finite() && blade_radius > 0.0) {
        return Err(format!(
            "helix blade radius must be finite and > 0 m, got {blade_radius}"
        ));
    }
    if !(start.is_finite() && stop.is_finite()) {
        return Err(format!(
            "helix start and stop heights must be finite, got {start} and {stop} m"
        ));
    }
    if stop == start {
        return Err(format!(
            "helix stop height equals the start height ({start} m): nothing to traverse"
        ));
    }
    match direction {
        HelixDirection::Down if stop > start => {
            return Err(format!(
                "downward helix must stop below its start, got start {start} m, stop {stop} m"
            ))
        }
        HelixDirection::Up if stop < start => {
            return Err(format!(
                "upward helix must stop above its start, got start {start} m, stop {stop} m"
            ))
        }
        _ => {}
    }
    if !axis.is_finite() || (axis.length() - 1.0).abs() > UNIT_AXIS_TOLERANCE {
        return Err(format!(
            "helix axis must be a unit vector, got {axis} (length {})",
            axis.length()
        ));
    }
    Ok(())
}

/// Blade angular speed ω = tip_speed / blade_radius, rad/s (thesis eq. 3.1).
pub fn helix_angular_speed(tip_speed: f64, blade_radius: f64) -> f64 {
    tip_speed / blade_radius
}

/// FT4-convention axial speed tip_speed·sin(helix_angle), m/s (what [`Motion::Ft4Helix`] uses).
pub fn ft4_axial_speed(tip_speed: f64, helix_angle: f64) -> f64 {
    tip_speed * helix_angle.sin()
}

/// Axial speed of an exact helix of angle α at radius r turning at ω: ω·r·tan α, m/s
/// (= tip_speed·tan α, 1/cos α times the FT4 value: +0.38 % at 5°).
pub fn exact_helix_axial_speed(tip_speed: f64, helix_angle: f64, blade_radius: f64) -> f64 {
    helix_angular_speed(tip_speed, blade_radius) * blade_radius * helix_angle.tan()
}

/// Time to travel from `start_height` to `stop_height` at the FT4 axial speed, s
/// (thesis: 55.05 mm to the floor in ≈ 6.3 s; its runs last 6.25 s).
pub fn helix_duration(
    tip_speed: f64,
    helix_angle: f64,
    start_height: f64,
    stop_height: f64,
) -> Result<f64, String> {
    if !(tip_speed.is_finite() && tip_speed > 0.0) {
        return Err(format!(
            "helix tip speed must be finite and > 0 m/s, got {tip_speed}"
        ));
    }
    if !(helix_angle.is_finite() && helix_angle > 0.0 && helix_angle < std::f64::consts::FRAC_PI_2)
    {
        return Err(format!(
            "helix angle must lie strictly between 0 and π/2 rad, got {helix_angle} rad"
        ));
    }
    if !(start_height.is_finite() && stop_height.is_finite()) {
        return Err(format!(
            "helix heights must be finite, got {start_height} and {stop_height} m"
        ));
    }
    Ok((stop_height - start_height).abs() / ft4_axial_speed(tip_speed, helix_angle))
}

/// The pose reached from `pose` after moving at constant velocities for `tau` seconds
/// (rotation about the moving origin).
fn advance(pose: &RigidPose, linear: Vec3, angular: Vec3, tau: f64) -> RigidPose {
    RigidPose {
        translation: pose.translation + linear * tau,
        rotation: (DQuat::from_scaled_axis(angular * tau) * pose.rotation).normalize(),
    }
}

/// A body at rest at `pose`.
fn at_rest(pose: RigidPose) -> BodyState {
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
        Motion::Ft4Helix {
            tip_speed,
            helix_angle,
            blade_radius,
            direction,
            start_height,
            stop_height,
            axis,
        } => {
            let sense = match direction {
                HelixDirection::Down => 1.0,
                HelixDirection::Up => -1.0,
            };
            let omega = *axis * (sense * helix_angular_speed(*tip_speed, *blade_radius));
            // Down: the origin descends (−axis); Up: it rises.
            let linear = *axis * (-sense * ft4_axial_speed(*tip_speed, *helix_angle));
            // Lateral position from `initial`, axial coordinate set to the start height.
            let start = RigidPose {
                translation: initial.translation
                    + *axis * (*start_height - axis.dot(initial.translation)),
                rotation: initial.rotation,
            };
            let duration = (stop_height - start_height).abs() / linear.length();
            if t < 0.0 {
                at_rest(start)
            } else if t < duration {
                BodyState {
                    pose: advance(&start, linear, omega, t),
                    linear_velocity: linear,
                    angular_velocity: omega,
                }
            } else {
                // Hold exactly at the stop height (no round-off from v·duration).
                let mut pose = advance(&start, linear, omega, duration);
                pose.translation += *axis * (*stop_height - axis.dot(pose.translation));
                at_rest(pose)
            }
        }
        Motion::Ft4Programme(p) => p.state_at(initial, t),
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

    const DEG5: f64 = 5.0 * std::f64::consts::PI / 180.0;

    fn thesis_down() -> Motion {
        Motion::ft4_thesis(HelixDirection::Down, 55.05e-3, 0.0)
    }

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
    fn kinematics_helix_thesis_speeds() {
        let s = state_at(&thesis_down(), &RigidPose::IDENTITY, 1.0);
        assert!((s.angular_velocity - Vec3::new(0.0, 0.0, 8.5106382)).length() < 1e-6);
        assert!((s.linear_velocity.z + 8.7156e-3).abs() < 1e-7);
        assert!(s.linear_velocity.truncate().length() == 0.0);
        assert!((helix_angular_speed(0.1, 0.01175) - 8.5106382).abs() < 1e-6);
        assert!((ft4_axial_speed(0.1, DEG5) - 8.7156e-3).abs() < 1e-7);
        let exact = exact_helix_axial_speed(0.1, DEG5, 0.01175);
        let ratio = exact / ft4_axial_speed(0.1, DEG5);
        assert!((ratio - 1.0 / DEG5.cos()).abs() < 1e-12);
        assert!((ratio - 1.0038198).abs() < 1e-6, "{ratio}");
    }

    #[test]
    fn kinematics_helix_tip_speed() {
        let r = 0.01175;
        let initial = RigidPose::from_translation(Vec3::new(0.0, 0.0, 0.03));
        let s = state_at(&thesis_down(), &initial, 2.0);
        let tip = s.pose.transform_point(Vec3::new(r, 0.0, 0.0));
        let w = 0.1 / r;
        let v_ax = 0.1 * DEG5.sin();
        let expected = ((w * r).powi(2) + v_ax * v_ax).sqrt();
        assert!((s.velocity_at(tip).length() - expected).abs() < 1e-12);
        // Tangential part is the 100 mm/s tip speed.
        assert!((s.velocity_at(tip).truncate().length() - 0.1).abs() < 1e-12);
    }

    #[test]
    fn kinematics_helix_heights_and_hold_after_stop() {
        let motion = thesis_down();
        // Lateral offset is kept, axial coordinate is replaced by the start height.
        let initial = RigidPose::from_translation(Vec3::new(1e-3, 2e-3, 0.2));
        let before = state_at(&motion, &initial, -1.0);
        assert!((before.pose.translation - Vec3::new(1e-3, 2e-3, 55.05e-3)).length() < 1e-15);
        assert_eq!(before.linear_velocity, Vec3::ZERO);
        assert_eq!(before.angular_velocity, Vec3::ZERO);
        let at0 = state_at(&motion, &initial, 0.0);
        assert_eq!(at0.pose, before.pose);
        let duration = helix_duration(0.1, DEG5, 55.05e-3, 0.0).unwrap();
        assert!((duration - 55.05 / 8.715574).abs() < 1e-5, "{duration}");
        assert!((duration - 6.25).abs() / 6.25 < 0.02);
        // The thesis's 6.25 s run ends ≈ 0.58 mm above the floor.
        let h625 = state_at(&motion, &initial, 6.25).pose.translation.z;
        assert!((h625 - (55.05e-3 - 6.25 * 0.1 * DEG5.sin())).abs() < 1e-12);
        assert!((h625 - 0.578e-3).abs() < 1e-5, "{h625}");
        let end = state_at(&motion, &initial, duration);
        assert_eq!(end.pose.translation.z, 0.0);
        assert_eq!(end.linear_velocity, Vec3::ZERO);
        assert_eq!(end.angular_velocity, Vec3::ZERO);
        let later = state_at(&motion, &initial, duration + 100.0);
        assert_eq!(later, end);
        // Rotated by ω·duration in total.
        let x = end.pose.transform_vector(Vec3::X);
        let theta = 0.1 / 0.01175 * duration;
        assert!((x - Vec3::new(theta.cos(), theta.sin(), 0.0)).length() < 1e-12);
    }

    #[test]
    fn kinematics_helix_up_is_the_same_helix_reversed() {
        let down = thesis_down();
        let up = Motion::ft4_thesis(HelixDirection::Up, 0.0, 55.05e-3);
        let duration = helix_duration(0.1, DEG5, 55.05e-3, 0.0).unwrap();
        let d = state_at(&down, &RigidPose::IDENTITY, 1.0);
        let u = state_at(&up, &RigidPose::IDENTITY, 1.0);
        assert_eq!(u.linear_velocity, -d.linear_velocity);
        assert_eq!(u.angular_velocity, -d.angular_velocity);
        assert!(u.linear_velocity.z > 0.0);
        // Starting up from where Down ended retraces Down's path backwards.
        let end = state_at(&down, &RigidPose::IDENTITY, duration).pose;
        for &t in &[0.0, 1.0, 3.3, duration] {
            let back = state_at(&up, &end, t).pose;
            let fwd = state_at(&down, &RigidPose::IDENTITY, duration - t).pose;
            assert!(
                (back.translation - fwd.translation).length() < 1e-12,
                "t {t}"
            );
            assert!(max_displacement(&back, &fwd, 0.01175) < 1e-11, "t {t}");
        }
        let top = state_at(&up, &end, duration + 1.0);
        assert_eq!(top.pose.translation.z, 55.05e-3);
        assert_eq!(top.linear_velocity, Vec3::ZERO);
    }

    #[test]
    fn kinematics_helix_tilted_axis() {
        let axis = Vec3::new(1.0, 1.0, 1.0).normalize();
        let motion = Motion::Ft4Helix {
            tip_speed: 0.1,
            helix_angle: DEG5,
            blade_radius: 0.01175,
            direction: HelixDirection::Down,
            start_height: 0.05,
            stop_height: 0.01,
            axis,
        };
        let s = state_at(&motion, &RigidPose::IDENTITY, 1.0);
        assert!((axis.dot(s.pose.translation) - (0.05 - ft4_axial_speed(0.1, DEG5))).abs() < 1e-15);
        assert!((s.angular_velocity - axis * (0.1 / 0.01175)).length() < 1e-12);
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
        let ok = (
            0.1,
            DEG5,
            0.01175,
            HelixDirection::Down,
            (0.05, 0.0),
            Vec3::Z,
        );
        assert!(validate_helix(ok.0, ok.1, ok.2, ok.3, ok.4, ok.5).is_ok());
        let cases = [
            (
                0.0,
                DEG5,
                0.01175,
                HelixDirection::Down,
                (0.05, 0.0),
                Vec3::Z,
                "tip speed",
            ),
            (
                -0.1,
                DEG5,
                0.01175,
                HelixDirection::Down,
                (0.05, 0.0),
                Vec3::Z,
                "tip speed",
            ),
            (
                0.1,
                0.0,
                0.01175,
                HelixDirection::Down,
                (0.05, 0.0),
                Vec3::Z,
                "angle",
            ),
            (
                0.1,
                1.6,
                0.01175,
                HelixDirection::Down,
                (0.05, 0.0),
                Vec3::Z,
                "angle",
            ),
            (
                0.1,
                DEG5,
                0.0,
                HelixDirection::Down,
                (0.05, 0.0),
                Vec3::Z,
                "radius",
            ),
            (
                0.1,
                DEG5,
                0.01175,
                HelixDirection::Down,
                (0.05, 0.05),
                Vec3::Z,
                "equals",
            ),
            (
                0.1,
                DEG5,
                0.01175,
                HelixDirection::Down,
                (0.0, 0.05),
                Vec3::Z,
                "below",
            ),
            (
                0.1,
                DEG5,
                0.01175,
                HelixDirection::Up,
                (0.05, 0.0),
                Vec3::Z,
                "above",
            ),
            (
                0.1,
                DEG5,
                0.01175,
                HelixDirection::Down,
                (0.05, 0.0),
                Vec3::new(0.0, 0.0, 2.0),
                "unit",
            ),
            (
                f64::NAN,
                DEG5,
                0.01175,
                HelixDirection::Down,
                (0.05, 0.0),
                Vec3::Z,
                "tip speed",
            ),
        ];
        for (v, a, r, d, h, axis, word) in cases {
            let err = validate_helix(v, a, r, d, h, axis).unwrap_err();
            assert!(err.contains(word), "{err:?} should mention {word:?}");
            let motion = Motion::Ft4Helix {
                tip_speed: v,
                helix_angle: a,
                blade_radius: r,
                direction: d,
                start_height: h.0,
                stop_height: h.1,
                axis,
            };
            assert!(motion.validate().is_err());
            assert!(try_state_at(&motion, &RigidPose::IDENTITY, 1.0).is_err());
            // Never panics: held at the initial pose.
            assert_eq!(
                state_at(&motion, &RigidPose::IDENTITY, 1.0),
                BodyState::default()
            );
        }
        assert!(helix_duration(0.0, DEG5, 0.05, 0.0).is_err());
        assert!(helix_duration(0.1, 2.0, 0.05, 0.0).is_err());
        let bad_phase = Motion::Phases(vec![Phase::dwell(-1.0)]);
        assert!(bad_phase.validate().unwrap_err().contains("duration"));
        let bad_const = Motion::Constant {
            linear: Vec3::new(f64::INFINITY, 0.0, 0.0),
            angular: Vec3::ZERO,
        };
        assert!(bad_const.validate().unwrap_err().contains("finite"));
        assert!(try_state_at(&Motion::Fixed, &RigidPose::IDENTITY, f64::NAN).is_err());
        assert!(Motion::Fixed.validate().is_ok());
        assert!(thesis_down().validate().is_ok());
    }
}
