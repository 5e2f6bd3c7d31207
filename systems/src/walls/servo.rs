//! Load-controlled bodies: a tool (a compression piston, a shear head under its normal
//! load) that travels along a direction at the speed a PI servo on its measured load
//! sets, instead of on a prescribed path.
//!
//! The load is the particles' push against the direction of travel, −F·d (F the force
//! on the body, d the unit direction): positive when the tool presses on the bed. With
//! e = target − load (and while the body carries no load, `approach_speed` if set), the
//! speed along d is u = k_p e + k_i ∫e dt, clamped to
//! ±`max_speed`; the integral is frozen while the output is saturated and pushing
//! further into saturation, and k_i |∫e dt| is kept ≤ min(k_p |target|, `max_speed`)
//! (anti-windup, Åström & Hägglund 2006, ch. 3: the integral can at most double the
//! proportional speed at zero load, so a slow approach through a loose top does not
//! wind it up). A tool commanded in speed integrates by itself, so k_p alone leaves no
//! steady error on a bed at rest; k_i removes the lag of a bed that creeps. So the tool advances while its load is below the target and
//! backs off above it. The load of a step is recorded at its end and drives the next
//! step's motion (one step of lag, as a real servo has a sampling delay); everything the
//! servo holds is in [`ServoState`], which restart files keep, so a run continued from
//! one moves its tools exactly as the uninterrupted run does.
//!
//! A servo is stable when its closed-loop time constant 1/(k_p k_bed) (k_bed the bed's
//! stiffness under the tool, N/m) is long against the bed's response time; `max_speed`
//! × dt must stay far below a particle radius.

use super::{BodyLoad, BodyVelocity, Pose, WallBody};
use crate::resources::SimTime;
use crate::Vec3;
use bevy_ecs::prelude::*;
use serde::{Deserialize, Serialize};

/// The settings of a load-controlled body (scenario: `motion: ForceServo((...))`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ForceServo {
    /// Direction of travel while the load is below the target (a piston pressing down:
    /// (0, 0, −1)); normalised when used.
    pub direction: Vec3,
    /// Target load at the start, N (a tester changes it as its test goes on).
    #[serde(default)]
    pub target_force: f64,
    /// Proportional gain k_p, m/s per N.
    pub gain: f64,
    /// Integral gain k_i, m/s per N·s (0: proportional only).
    #[serde(default)]
    pub integral_gain: f64,
    /// Speed limit, m/s.
    pub max_speed: f64,
    /// Speed while the body's load is at most `approach_below` × the target (the
    /// approach to the bed, as the instrument's piston comes down until it meets a set
    /// load), m/s; 0: the servo's own speed throughout.
    #[serde(default)]
    pub approach_speed: f64,
    /// The fraction of the target up to which the approach speed applies (0: only while
    /// the body carries no load at all).
    #[serde(default)]
    pub approach_below: f64,
    /// Angular velocity about the body origin at the start (a turning shear head), rad/s;
    /// a tester may change it as its test goes on ([`ServoState::angular`]).
    #[serde(default)]
    pub angular: Vec3,
}

impl ForceServo {
    /// Checks the numbers; the error says which one and what it must be.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.direction.is_finite() && self.direction.length() > 0.0) {
            return Err(format!(
                "ForceServo.direction must be a finite non-zero vector, got {}",
                self.direction
            ));
        }
        for (name, v, zero_ok) in [
            ("target_force", self.target_force, true),
            ("gain", self.gain, false),
            ("integral_gain", self.integral_gain, true),
            ("max_speed", self.max_speed, false),
            ("approach_speed", self.approach_speed, true),
            ("approach_below", self.approach_below, true),
        ] {
            let ok = v.is_finite() && (v > 0.0 || (zero_ok && v == 0.0));
            if !ok {
                let bound = if zero_ok { ">= 0" } else { "> 0" };
                return Err(format!(
                    "ForceServo.{name} must be finite and {bound}, got {v}"
                ));
            }
        }
        if !self.angular.is_finite() {
            return Err(format!(
                "ForceServo.angular must be finite, got {}",
                self.angular
            ));
        }
        Ok(())
    }

    /// The unit direction of travel.
    pub fn unit_direction(&self) -> Vec3 {
        self.direction.normalize_or(Vec3::NEG_Z)
    }
}

/// What a servo holds between steps (restart files keep it).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ServoState {
    /// Target load, N.
    pub target_force: f64,
    /// Distance travelled along the direction from the initial pose, m.
    pub travel: f64,
    /// Speed along the direction in the last step, m/s.
    pub speed: f64,
    /// ∫(target − load) dt, N·s.
    pub integral: f64,
    /// Load measured at the end of the last step, N.
    pub load: f64,
    /// Angular velocity about the body origin, rad/s (starts as [`ForceServo::angular`];
    /// a tester turns a shear head on and off through it).
    #[serde(default)]
    pub angular: Vec3,
    /// Rotation turned so far, applied before the initial pose's rotation.
    #[serde(default)]
    pub rotation: crate::Quat,
    /// Angle turned so far, rad (the sum of |angular|·dt).
    #[serde(default)]
    pub turned: f64,
}

impl ServoState {
    /// The state of a servo before its first step.
    pub fn new(servo: &ForceServo) -> Self {
        ServoState {
            target_force: servo.target_force,
            angular: servo.angular,
            ..Default::default()
        }
    }

    /// Turns the body by its angular velocity over `dt`.
    pub fn turn(&mut self, dt: f64) {
        if self.angular != Vec3::ZERO {
            self.rotation =
                (crate::Quat::from_scaled_axis(self.angular * dt) * self.rotation).normalize();
            self.turned += self.angular.length() * dt;
        }
    }
}

/// A load-controlled body: its settings, its pose before any travel and its state.
#[derive(Component, Clone, Debug)]
pub struct ServoBody {
    /// Settings.
    pub servo: ForceServo,
    /// Pose at t = 0, before any travel.
    pub initial: Pose,
    /// State.
    pub state: ServoState,
}

/// One servo update: the speed along the direction for a step of `dt` given the load
/// measured in the last step (see the module doc), updating the integral in `state`.
pub fn servo_speed(servo: &ForceServo, state: &mut ServoState, dt: f64) -> f64 {
    let approaching = state.load <= servo.approach_below * state.target_force;
    if approaching && state.target_force > 0.0 && servo.approach_speed > 0.0 {
        // not bearing on the bed yet: approach (the integral waits for the contact)
        return servo.approach_speed;
    }
    let error = state.target_force - state.load;
    let integral = state.integral + error * dt;
    let raw = servo.gain * error + servo.integral_gain * integral;
    let limit = servo.max_speed;
    let saturated = raw.abs() > limit;
    // integrate only while that does not push further into saturation
    if !(saturated && raw * error > 0.0) {
        state.integral = integral;
    }
    if servo.integral_gain > 0.0 {
        // the integral may at most double the proportional speed at zero load, so that
        // a long approach through a loose top cannot wind it up into an overshoot
        let bound = (servo.gain * state.target_force.abs()).min(limit) / servo.integral_gain;
        state.integral = state.integral.clamp(-bound, bound);
    }
    (servo.gain * error + servo.integral_gain * state.integral).clamp(-limit, limit)
}

/// The load a body's force puts on its servo: the push against the direction of travel.
pub fn servo_load(force: Vec3, unit_direction: Vec3) -> f64 {
    -force.dot(unit_direction)
}

/// The pose of a servo body after `travel` along `d` and a turn by `rotation`.
pub fn servo_pose(initial: &Pose, d: Vec3, travel: f64, rotation: crate::Quat) -> Pose {
    Pose {
        translation: initial.translation + d * travel,
        rotation: rotation * initial.rotation,
    }
}

/// Moves every servo body for this step from the load of the last (kinematics stage).
pub fn drive_servo_bodies(
    time: Res<SimTime>,
    hold: Option<Res<super::stage::HoldKinematics>>,
    mut q: Query<(&mut ServoBody, &mut Pose, &mut BodyVelocity)>,
) {
    let held = hold.is_some_and(|h| h.0);
    for (mut body, mut pose, mut v) in &mut q {
        let d = body.servo.unit_direction();
        if held {
            *pose = body.initial;
            *v = BodyVelocity {
                origin: pose.translation,
                ..Default::default()
            };
            continue;
        }
        let ServoBody {
            servo,
            initial,
            state,
        } = &mut *body;
        let speed = servo_speed(servo, state, time.dt);
        state.speed = speed;
        state.travel += speed * time.dt;
        state.turn(time.dt);
        *pose = servo_pose(initial, d, state.travel, state.rotation);
        *v = BodyVelocity {
            linear: d * speed,
            angular: state.angular,
            origin: pose.translation,
        };
    }
}

/// Records each servo body's load at the end of the step (statistics stage).
pub fn record_servo_loads(mut q: Query<(&mut ServoBody, &BodyLoad)>) {
    for (mut body, load) in &mut q {
        let d = body.servo.unit_direction();
        body.state.load = servo_load(load.force, d);
    }
}

/// The servo states by body index, for a restart file.
pub fn capture_servo_states(world: &mut World) -> Vec<(u16, ServoState)> {
    let mut q = world.query::<(&WallBody, &ServoBody)>();
    let mut v: Vec<_> = q.iter(world).map(|(w, s)| (w.index, s.state)).collect();
    v.sort_by_key(|s| s.0);
    v
}

/// Puts saved servo states back (by body index) and poses the bodies accordingly.
pub fn restore_servo_states(world: &mut World, saved: &[(u16, ServoState)]) {
    let mut q = world.query::<(&WallBody, &mut ServoBody, &mut Pose)>();
    for (w, mut body, mut pose) in q.iter_mut(world) {
        if let Some((_, s)) = saved.iter().find(|(i, _)| *i == w.index) {
            body.state = *s;
            let d = body.servo.unit_direction();
            *pose = servo_pose(&body.initial, d, s.travel, s.rotation);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn piston(gain: f64, integral_gain: f64) -> ForceServo {
        ForceServo {
            direction: Vec3::NEG_Z,
            target_force: 10.0,
            gain,
            integral_gain,
            max_speed: 0.01,
            approach_speed: 0.0,
            approach_below: 0.0,
            angular: Vec3::ZERO,
        }
    }

    /// A piston on a linear spring F = k max(0, −z) (z its height, the spring's top at
    /// 0), starting `gap` above it; returns the load history at dt.
    fn on_spring(servo: &ForceServo, k: f64, gap: f64, dt: f64, steps: usize) -> Vec<f64> {
        let mut s = ServoState {
            target_force: servo.target_force,
            ..Default::default()
        };
        let d = servo.unit_direction();
        let mut loads = Vec::with_capacity(steps);
        for _ in 0..steps {
            let v = servo_speed(servo, &mut s, dt);
            s.travel += v * dt;
            let z = gap + d.z * s.travel;
            // the spring pushes up (+z) on the piston: force on the body
            let force = Vec3::new(0.0, 0.0, k * (-z).max(0.0));
            s.load = servo_load(force, d);
            loads.push(s.load);
        }
        loads
    }

    #[test]
    fn the_load_is_the_push_against_the_travel() {
        // a piston moving down, pushed up by 3 N: load +3 N
        assert_eq!(servo_load(Vec3::new(0.0, 0.0, 3.0), Vec3::NEG_Z), 3.0);
        // pulled down (adhesion): a negative load
        assert_eq!(servo_load(Vec3::new(1.0, 0.0, -2.0), Vec3::NEG_Z), -2.0);
    }

    #[test]
    fn a_pi_servo_holds_its_target_on_a_spring_within_two_percent() {
        let servo = piston(2e-4, 2e-3);
        // 1 mm above a 2e4 N/m spring: approach at the speed limit, then hold 10 N
        let loads = on_spring(&servo, 2e4, 1e-3, 1e-4, 40_000);
        let settled = &loads[30_000..];
        let worst = settled
            .iter()
            .map(|l| (l - 10.0).abs() / 10.0)
            .fold(0.0, f64::max);
        assert!(worst < 0.02, "worst relative error once settled {worst}");
        // and it converges: within 0.1 % at the end (3.4e-4 N off after 4 s)
        assert!((loads.last().unwrap() - 10.0).abs() < 1e-2);
    }

    #[test]
    fn the_speed_limit_holds_and_the_integral_does_not_wind_up() {
        let servo = piston(1e-3, 1e-2);
        let mut s = ServoState {
            target_force: 10.0,
            ..Default::default()
        };
        // a long approach at the limit (no load at all)
        for _ in 0..100_000 {
            let v = servo_speed(&servo, &mut s, 1e-4);
            assert!(v.abs() <= servo.max_speed);
        }
        let bound = (servo.gain * servo.target_force).min(servo.max_speed);
        assert!(servo.integral_gain * s.integral.abs() <= bound * (1.0 + 1e-12));
        // the overshoot after a 5 mm approach at the speed limit is the one after a
        // 10 µm approach (the PI's own, 12.1 N): the integral did not grow on the way
        // (without anti-windup the long approach overshoots to 38 N)
        let peak = |gap: f64| {
            on_spring(&servo, 2e4, gap, 1e-4, 60_000)
                .into_iter()
                .fold(0.0, f64::max)
        };
        let (long, short) = (peak(5e-3), peak(1e-5));
        assert!(
            long < 1.02 * short,
            "peak {long} N after the long approach, {short} N after the short"
        );
    }

    #[test]
    fn a_proportional_servo_backs_off_above_its_target() {
        let servo = piston(1e-3, 0.0);
        let mut s = ServoState {
            target_force: 10.0,
            load: 20.0,
            ..Default::default()
        };
        // above the target the speed along the direction is negative: the piston rises
        assert_eq!(servo_speed(&servo, &mut s, 1e-4), -0.01);
        s.load = 9.0;
        assert!((servo_speed(&servo, &mut s, 1e-4) - 1e-3).abs() < 1e-15);
    }

    #[test]
    fn an_unloaded_body_approaches_at_its_approach_speed() {
        let mut servo = piston(1e-4, 1e-3);
        servo.approach_speed = 0.02;
        let mut s = ServoState {
            target_force: 10.0,
            ..Default::default()
        };
        assert_eq!(servo_speed(&servo, &mut s, 1e-4), 0.02);
        assert_eq!(s.integral, 0.0);
        // bearing on the bed: the servo's own (slow) speed
        s.load = 1.0;
        assert!((servo_speed(&servo, &mut s, 1e-4) - (9e-4 + 1e-3 * 9e-4)).abs() < 1e-12);
        // with approach_below 0.25 it approaches up to 2.5 N
        servo.approach_below = 0.25;
        s.load = 2.5;
        assert_eq!(servo_speed(&servo, &mut s, 1e-4), 0.02);
        s.load = 2.6;
        assert!(servo_speed(&servo, &mut s, 1e-4) < 0.01);
    }

    #[test]
    fn bad_settings_are_named() {
        let mut s = piston(1e-3, 0.0);
        s.max_speed = 0.0;
        assert!(s.validate().unwrap_err().contains("max_speed"));
        let mut s = piston(1e-3, 0.0);
        s.direction = Vec3::ZERO;
        assert!(s.validate().unwrap_err().contains("direction"));
        let mut s = piston(1e-3, 0.0);
        s.approach_speed = -1.0;
        assert!(s.validate().unwrap_err().contains("approach_speed"));
        assert!(piston(1e-3, 0.0).validate().is_ok());
    }

    #[test]
    fn a_turning_body_turns_by_its_rate_and_stops_when_told() {
        let mut servo = piston(1e-3, 0.0);
        servo.angular = Vec3::new(0.0, 0.0, 2.0);
        let mut s = ServoState::new(&servo);
        assert_eq!(s.angular, servo.angular);
        let dt = 1e-4;
        for _ in 0..5000 {
            s.turn(dt);
        }
        // 0.5 s at 2 rad/s: 1 rad about +z
        let (axis, angle) = s.rotation.to_axis_angle();
        assert!((angle - 1.0).abs() < 1e-9, "{angle}");
        assert!((axis - Vec3::Z).length() < 1e-9);
        assert!((s.turned - 1.0).abs() < 1e-9);
        // stopped: the pose stays where it is
        s.angular = Vec3::ZERO;
        let before = s.rotation;
        s.turn(dt);
        assert_eq!(s.rotation, before);
        let initial = Pose {
            translation: Vec3::new(0.0, 0.0, 0.02),
            rotation: crate::Quat::IDENTITY,
        };
        let pose = servo_pose(&initial, Vec3::NEG_Z, 0.005, s.rotation);
        assert!((pose.translation.z - 0.015).abs() < 1e-15);
        let x = pose.rotation * Vec3::X;
        assert!((x - Vec3::new(1f64.cos(), 1f64.sin(), 0.0)).length() < 1e-9);
    }
}
