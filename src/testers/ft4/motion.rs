//! The FT4 blade's helical traverse (thesis ch. 3) as a prescribed motion the engine
//! follows through its `MotionLaw` interface: the blade turns at ω = tip_speed /
//! blade_radius (100 mm/s over 11.75 mm = 8.5106 rad/s) and descends at tip_speed·sin α
//! (8.7156 mm/s for α = 5°). An exact helix of angle α at radius r would advance
//! ω·r·tan α per second instead ([`exact_helix_axial_speed`]), 1/cos α − 1 ≈ 0.38 %
//! faster at 5°. The scenario writes it `motion: Ft4Helix(tip_speed: ..., ...)`; the
//! programmes of conditioning and test traverses are in [`super::programme`].

use super::programme::Ft4Programme;
use powdersim_systems::walls::kinematics::{
    advance, at_rest, BodyState, Motion, MotionLaw, PrescribedMotion, RigidPose,
    UNIT_AXIS_TOLERANCE,
};
use powdersim_systems::Vec3;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Which way the FT4 blade travels along its axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum HelixDirection {
    /// Height decreases; ω = +ω·axis (counter-clockwise seen from above along +axis).
    Down,
    /// Height increases; ω = −ω·axis: the same helix, reversed.
    Up,
}

/// The default blade axis, +z (the scenario's default for `axis`).
pub fn default_axis() -> Vec3 {
    Vec3::Z
}

/// The FT4 blade's helical traverse: rotation at ω = tip_speed / blade_radius about
/// `axis`, axial speed tip_speed·sin(helix_angle), from `start_height` to `stop_height`
/// (the body origin's coordinate along `axis`), starting at t = 0 and stopping there.
/// Down turns with ω along +axis (counter-clockwise seen from above) so the blade screws
/// into the powder; Up reverses both. The blade geometry's twist must match this sense.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ft4Helix {
    /// Blade tip speed, m/s (FT4: 0.1).
    pub tip_speed: f64,
    /// Helix angle, rad, in (0, π/2) (FT4: 5°).
    pub helix_angle: f64,
    /// Blade radius, m (FT4: 11.75 mm).
    pub blade_radius: f64,
    /// Down (height decreasing) or Up (increasing).
    pub direction: HelixDirection,
    /// Height of the body origin along `axis` at t ≤ 0, m.
    pub start_height: f64,
    /// Height at which the blade stops, m.
    pub stop_height: f64,
    /// Unit rotation axis, pointing "up".
    pub axis: Vec3,
}

impl Ft4Helix {
    /// The thesis's FT4 blade motion (tip 100 mm/s, 5°, r = 11.75 mm, axis +z).
    pub fn thesis(direction: HelixDirection, start_height: f64, stop_height: f64) -> Self {
        Ft4Helix {
            tip_speed: 0.1,
            helix_angle: 5f64.to_radians(),
            blade_radius: 0.01175,
            direction,
            start_height,
            stop_height,
            axis: Vec3::Z,
        }
    }

    /// The engine motion that follows it.
    pub fn motion(self) -> Motion {
        Motion::Prescribed(PrescribedMotion(Arc::new(self)))
    }
}

impl MotionLaw for Ft4Helix {
    fn validate(&self) -> Result<(), String> {
        validate_helix(
            self.tip_speed,
            self.helix_angle,
            self.blade_radius,
            self.direction,
            (self.start_height, self.stop_height),
            self.axis,
        )
    }

    fn state_at(&self, initial: &RigidPose, t: f64) -> BodyState {
        let Ft4Helix {
            tip_speed,
            helix_angle,
            blade_radius,
            direction,
            start_height,
            stop_height,
            axis,
        } = self;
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

    fn velocities(&self) -> Vec<(Vec3, Vec3)> {
        vec![(
            self.axis * ft4_axial_speed(self.tip_speed, self.helix_angle),
            self.axis * helix_angular_speed(self.tip_speed, self.blade_radius),
        )]
    }
}

impl MotionLaw for Ft4Programme {
    fn validate(&self) -> Result<(), String> {
        Ft4Programme::validate(self).map_err(|e| format!("Ft4Programme: {e}"))
    }

    fn state_at(&self, initial: &RigidPose, t: f64) -> BodyState {
        Ft4Programme::state_at(self, initial, t)
    }

    fn velocities(&self) -> Vec<(Vec3, Vec3)> {
        Ft4Programme::velocities(self)
    }
}

/// Errors unless the tip speed is positive and the helix angle lies in (0, π/2).
fn check_speed_and_angle(tip_speed: f64, helix_angle: f64) -> Result<(), String> {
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
    Ok(())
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
    check_speed_and_angle(tip_speed, helix_angle)?;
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

/// FT4-convention axial speed tip_speed·sin(helix_angle), m/s (what [`Ft4Helix`] uses).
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
    check_speed_and_angle(tip_speed, helix_angle)?;
    if !(start_height.is_finite() && stop_height.is_finite()) {
        return Err(format!(
            "helix heights must be finite, got {start_height} and {stop_height} m"
        ));
    }
    Ok((stop_height - start_height).abs() / ft4_axial_speed(tip_speed, helix_angle))
}

#[cfg(test)]
mod tests {
    use super::*;
    use powdersim_systems::walls::kinematics::{max_displacement, state_at, try_state_at};

    const DEG5: f64 = 5.0 * std::f64::consts::PI / 180.0;

    fn thesis_down() -> Motion {
        Ft4Helix::thesis(HelixDirection::Down, 55.05e-3, 0.0).motion()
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
        let up = Ft4Helix::thesis(HelixDirection::Up, 0.0, 55.05e-3).motion();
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
        let motion = Ft4Helix {
            tip_speed: 0.1,
            helix_angle: DEG5,
            blade_radius: 0.01175,
            direction: HelixDirection::Down,
            start_height: 0.05,
            stop_height: 0.01,
            axis,
        }
        .motion();
        let s = state_at(&motion, &RigidPose::IDENTITY, 1.0);
        assert!((axis.dot(s.pose.translation) - (0.05 - ft4_axial_speed(0.1, DEG5))).abs() < 1e-15);
        assert!((s.angular_velocity - axis * (0.1 / 0.01175)).length() < 1e-12);
    }

    #[test]
    fn bad_helices_give_errors_not_panics() {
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
            let motion = Ft4Helix {
                tip_speed: v,
                helix_angle: a,
                blade_radius: r,
                direction: d,
                start_height: h.0,
                stop_height: h.1,
                axis,
            }
            .motion();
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
        assert!(thesis_down().validate().is_ok());
    }
}
