//! The shear-cell test's plugin: the phase sequence (consolidate, then pre-shear, relax
//! and shear for each point) on the head's servo and turning rate, the averaged samples
//! of normal and shear stress, and the end of each phase.

use super::{Ft4ShearCellSpec, StressHold, TurnPhase};
use bevy_app::{App, Plugin};
use bevy_ecs::prelude::*;
use powdersim_systems::resources::SimTime;
use powdersim_systems::sets::{Step, StepSet};
use powdersim_systems::walls::servo::{record_servo_loads, ServoBody};
use powdersim_systems::walls::{BodyLoad, WallBody};
use powdersim_systems::Vec3;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// The head's axis of rotation (the vessel's): turning is counter-clockwise from above.
const AXIS: Vec3 = Vec3::Z;

/// What the head is doing.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Phase {
    /// Coming down and consolidating the bed at σ_pre, not turning.
    Consolidate,
    /// Turning under σ_pre until the shear stress is steady.
    PreShear,
    /// Not turning, the normal stress brought to the shear point's.
    Relax,
    /// Turning under the shear point's normal stress until it fails.
    Shear,
}

/// One sample: the load and torque averaged over the sample interval.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ShearSample {
    /// Time at the end of the interval, s.
    pub time: f64,
    /// The phase.
    pub phase: Phase,
    /// Index of the shear point the phase belongs to (0 for the consolidation).
    pub point: usize,
    /// Normal stress F/(πR²), Pa.
    pub normal_stress: f64,
    /// Shear stress 3T/(2πR³), Pa.
    pub shear_stress: f64,
    /// Rotation since the phase began, rad.
    pub phase_angle: f64,
    /// Height of the vanes' tips above the floor, m.
    pub tip_height: f64,
}

/// How a phase ended.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PhaseOutcome {
    /// The phase.
    pub phase: Phase,
    /// Its shear point.
    pub point: usize,
    /// Target normal stress, Pa.
    pub target_normal_stress: f64,
    /// Measured normal stress, Pa: a pre-shear's over its last window, a shear's over the
    /// window of its peak, a hold's over its last window.
    pub normal_stress: f64,
    /// Shear stress, Pa: a pre-shear's steady value, a shear's peak.
    pub shear_stress: f64,
    /// Rotation during the phase, rad.
    pub angle: f64,
    /// Duration, s.
    pub duration: f64,
    /// Whether it ended on its criterion (false: at max_angle or max_time).
    pub on_criterion: bool,
    /// Vane-tip height at the end, m.
    pub tip_height: f64,
}

/// The test in progress (a resource; run_state.json keeps it for `--resume`).
#[derive(Resource, Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ShearTest {
    /// Body index of the head.
    pub head: u16,
    /// Head radius R, m.
    pub radius: f64,
    /// The settings.
    pub spec: Ft4ShearCellSpec,
    /// Vane-tip height before any travel, m.
    pub start_tip_height: f64,
    /// Bed top when the test began (highest particle top), m.
    pub bed_top: f64,
    /// Bed mass, kg (after the head's insertion).
    pub bed_mass: f64,
    /// Particles removed where the head was put into the bed.
    #[serde(default)]
    pub removed_by_insertion: usize,
    /// Current phase.
    pub phase: Phase,
    /// Current shear point.
    pub point: usize,
    /// When the phase began, s.
    pub phase_start: f64,
    /// Head rotation (total) when the phase began, rad.
    pub phase_turned: f64,
    /// End of the current sample interval, s.
    pub next_sample: f64,
    /// Sums over the current interval: load (N), resisting torque (N·m), steps.
    pub sums: (f64, f64, u32),
    /// The current shear's peak: (window-mean τ, window-mean σ, phase angle).
    pub peak: Option<(f64, f64, f64)>,
    /// All samples.
    pub series: Vec<ShearSample>,
    /// The phases ended, in order.
    pub outcomes: Vec<PhaseOutcome>,
    /// All shear points done.
    pub done: bool,
}

impl ShearTest {
    /// A test not yet started, on the head of body index `head` (radius, m), its vanes'
    /// tips at `tip` (m) before any travel.
    pub fn new(head: u16, radius: f64, spec: Ft4ShearCellSpec, tip: f64) -> Self {
        ShearTest {
            head,
            radius,
            next_sample: spec.sample_interval,
            spec,
            start_tip_height: tip,
            bed_top: 0.0,
            bed_mass: 0.0,
            removed_by_insertion: 0,
            phase: Phase::Consolidate,
            point: 0,
            phase_start: 0.0,
            phase_turned: 0.0,
            sums: (0.0, 0.0, 0),
            peak: None,
            series: Vec::new(),
            outcomes: Vec::new(),
            done: false,
        }
    }

    /// Starts the test at t = 0 on a bed whose top is at `top` (m) of mass `mass` (kg).
    pub fn start(&mut self, top: f64, mass: f64) {
        *self = ShearTest {
            bed_top: top,
            bed_mass: mass,
            ..ShearTest::new(
                self.head,
                self.radius,
                self.spec.clone(),
                self.start_tip_height,
            )
        };
    }

    /// The head's area πR², m².
    pub fn area(&self) -> f64 {
        PI * self.radius * self.radius
    }

    /// Shear stress of a resisting torque, τ = 3T/(2πR³), Pa.
    pub fn shear_stress_of(&self, torque: f64) -> f64 {
        3.0 * torque / (2.0 * PI * self.radius.powi(3))
    }

    /// The normal stress the servo holds now, Pa.
    pub fn target_stress(&self) -> f64 {
        match self.phase {
            Phase::Consolidate | Phase::PreShear => self.spec.pre_shear_stress,
            Phase::Relax | Phase::Shear => self.spec.shear_stresses[self.point],
        }
    }

    /// The head's angular velocity now, rad/s.
    pub fn angular_velocity(&self) -> Vec3 {
        match self.phase {
            Phase::PreShear | Phase::Shear if !self.done => AXIS * self.spec.rotation_rate,
            _ => Vec3::ZERO,
        }
    }

    /// Adds one step's load (N) and resisting torque (N·m) at `time`; at the end of a
    /// sample interval takes the sample and returns whether the phase ended.
    pub fn add_step(
        &mut self,
        time: f64,
        load: f64,
        torque: f64,
        turned: f64,
        travel: f64,
    ) -> bool {
        self.sums.0 += load;
        self.sums.1 += torque;
        self.sums.2 += 1;
        if time + 1e-12 < self.next_sample {
            return false;
        }
        let n = f64::from(self.sums.2.max(1));
        let sample = ShearSample {
            time,
            phase: self.phase,
            point: self.point,
            normal_stress: self.sums.0 / n / self.area(),
            shear_stress: self.shear_stress_of(self.sums.1 / n),
            phase_angle: turned - self.phase_turned,
            tip_height: self.start_tip_height - travel,
        };
        self.sums = (0.0, 0.0, 0);
        self.next_sample += self.spec.sample_interval;
        self.series.push(sample);
        let outcome = match self.phase {
            Phase::Consolidate => self.hold_ended(&self.spec.consolidation, time),
            Phase::Relax => self.hold_ended(&self.spec.relax, time),
            Phase::PreShear => self.pre_shear_ended(time),
            Phase::Shear => self.shear_ended(time),
        };
        let Some(outcome) = outcome else {
            return false;
        };
        self.outcomes.push(outcome);
        let last = self.spec.shear_stresses.len() - 1;
        match self.phase {
            Phase::Consolidate => self.phase = Phase::PreShear,
            Phase::PreShear => self.phase = Phase::Relax,
            Phase::Relax => self.phase = Phase::Shear,
            Phase::Shear if self.point < last => {
                self.point += 1;
                self.phase = Phase::PreShear;
            }
            Phase::Shear => self.done = true,
        }
        self.phase_start = time;
        self.phase_turned = turned;
        self.peak = None;
        true
    }

    /// This phase's samples (the series' tail).
    fn of_phase(&self) -> &[ShearSample] {
        let first = self
            .series
            .iter()
            .rposition(|s| s.phase != self.phase || s.point != self.point)
            .map_or(0, |k| k + 1);
        &self.series[first..]
    }

    fn outcome(&self, time: f64, sigma: f64, tau: f64, on_criterion: bool) -> PhaseOutcome {
        let last = self.series.last().expect("a sample was just taken");
        PhaseOutcome {
            phase: self.phase,
            point: self.point,
            target_normal_stress: self.target_stress(),
            normal_stress: sigma,
            shear_stress: tau,
            angle: last.phase_angle,
            duration: time - self.phase_start,
            on_criterion,
            tip_height: last.tip_height,
        }
    }

    fn hold_ended(&self, hold: &StressHold, time: f64) -> Option<PhaseOutcome> {
        let held = time - self.phase_start;
        if held + 1e-12 < hold.min_time {
            return None;
        }
        let window = of_window(self.of_phase(), |s| s.time, time - hold.window, time);
        let (sigma, tau) = means(window);
        let target = self.target_stress();
        let on_target = (sigma - target).abs() <= hold.stress_tolerance * target;
        let over = held + 1e-12 >= hold.max_time;
        (on_target || over).then(|| self.outcome(time, sigma, tau, on_target))
    }

    fn pre_shear_ended(&self, time: f64) -> Option<PhaseOutcome> {
        let p: &TurnPhase = &self.spec.pre_shear;
        let samples = self.of_phase();
        let angle = samples.last()?.phase_angle;
        let over = angle + 1e-12 >= p.max_angle;
        if angle + 1e-12 < p.min_angle && !over {
            return None;
        }
        let w = p.window_angle;
        let (sigma, tau) = means(of_window(samples, |s| s.phase_angle, angle - w, angle));
        let (_, before) = means(of_window(
            samples,
            |s| s.phase_angle,
            angle - 2.0 * w,
            angle - w,
        ));
        let steady = tau > 0.0 && (tau - before).abs() <= p.tolerance * tau;
        (steady || over).then(|| self.outcome(time, sigma, tau, steady))
    }

    fn shear_ended(&mut self, time: f64) -> Option<PhaseOutcome> {
        let p = self.spec.shear;
        let samples = self.of_phase();
        let angle = samples.last()?.phase_angle;
        let (sigma, tau) = means(of_window(
            samples,
            |s| s.phase_angle,
            angle - p.window_angle,
            angle,
        ));
        // the window mean is a candidate for the peak once a whole window has turned
        if angle + 1e-12 >= p.window_angle && self.peak.is_none_or(|(peak, _, _)| tau > peak) {
            self.peak = Some((tau, sigma, angle));
        }
        let (peak, peak_sigma, peak_angle) = self.peak?;
        let over = angle + 1e-12 >= p.max_angle;
        if angle + 1e-12 < p.min_angle && !over {
            return None;
        }
        let failed = tau < (1.0 - p.tolerance) * peak;
        let plateau = angle - peak_angle + 1e-12 >= p.window_angle;
        let ended = failed || plateau;
        (ended || over).then(|| self.outcome(time, peak_sigma, peak, ended))
    }
}

/// The samples whose key lies in (from, to].
fn of_window(
    samples: &[ShearSample],
    key: impl Fn(&ShearSample) -> f64,
    from: f64,
    to: f64,
) -> &[ShearSample] {
    let a = samples.partition_point(|s| key(s) <= from + 1e-12);
    let b = samples.partition_point(|s| key(s) <= to + 1e-12);
    &samples[a..b.max(a)]
}

/// Mean normal and shear stress of some samples, Pa (0 for none).
fn means(samples: &[ShearSample]) -> (f64, f64) {
    if samples.is_empty() {
        return (0.0, 0.0);
    }
    let n = samples.len() as f64;
    (
        samples.iter().map(|s| s.normal_stress).sum::<f64>() / n,
        samples.iter().map(|s| s.shear_stress).sum::<f64>() / n,
    )
}

/// Adds the test and its system (after the servo loads are recorded).
pub struct ShearTestPlugin {
    /// The test, not yet started.
    pub test: ShearTest,
}

impl Plugin for ShearTestPlugin {
    fn build(&self, app: &mut App) {
        powdersim_plugins::register_plugin_name(app, "ft4_shear_cell");
        app.insert_resource(self.test.clone());
        app.add_systems(
            Step,
            run_shear_test
                .after(record_servo_loads)
                .in_set(StepSet::Statistics),
        );
    }
}

/// Accumulates the head's load and torque, ends phases, and sets the servo's target and
/// the head's turning rate for the next step.
pub fn run_shear_test(
    time: Res<SimTime>,
    mut test: ResMut<ShearTest>,
    mut q: Query<(&WallBody, &mut ServoBody, &BodyLoad)>,
) {
    let Some((_, mut servo, load)) = q.iter_mut().find(|(w, _, _)| w.index == test.head) else {
        return; // the head enters after the fill
    };
    if !test.done {
        let resisting = -load.torque.dot(AXIS);
        let (turned, travel, normal) = (servo.state.turned, servo.state.travel, servo.state.load);
        if test.add_step(time.t, normal, resisting, turned, travel) {
            // a new phase starts its servo afresh (no integral carried over)
            servo.state.integral = 0.0;
        }
    }
    servo.state.target_force = if test.done {
        0.0
    } else {
        test.target_stress() * test.area()
    };
    servo.state.angular = test.angular_velocity();
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec() -> Ft4ShearCellSpec {
        ron::from_str("(head: \"head\", shear_stresses: [6000.0, 3000.0], sample_interval: 0.001, pre_shear: (min_angle: 0.02, max_angle: 1.0, window_angle: 0.01, tolerance: 0.05), shear: (min_angle: 0.01, max_angle: 1.0, window_angle: 0.01, tolerance: 0.05))").unwrap()
    }

    /// Drives the test with a synthetic bed: the normal load follows the target at once,
    /// the torque is `tau(phase, angle)` converted back through the head's radius.
    fn drive(tau: impl Fn(Phase, usize, f64) -> f64, steps: usize) -> ShearTest {
        let mut t = ShearTest::new(0, 0.012, spec(), 0.03);
        t.start(0.02, 0.01);
        let dt = 1e-4;
        let (mut turned, mut time) = (0.0, 0.0);
        for _ in 0..steps {
            time += dt;
            turned += t.angular_velocity().length() * dt;
            let load = t.target_stress() * t.area();
            let angle = turned - t.phase_turned;
            let torque = tau(t.phase, t.point, angle) * 2.0 * PI * t.radius.powi(3) / 3.0;
            t.add_step(time, load, torque, turned, 0.0);
            if t.done {
                break;
            }
        }
        t
    }

    #[test]
    fn the_phases_follow_the_procedure_and_find_the_peaks() {
        // pre-shear rises to a steady 5 kPa; each shear peaks at 0.6 σ_i at 0.05 rad and
        // falls to 0.5 σ_i
        let t = drive(
            |phase, point, a| {
                let sigma = [6000.0, 3000.0][point];
                match phase {
                    Phase::PreShear => 5000.0 * (1.0 - (-a / 0.01).exp()),
                    Phase::Shear if a < 0.05 => 0.6 * sigma * a / 0.05,
                    Phase::Shear => (0.6 - 2.0 * (a - 0.05)).max(0.5) * sigma,
                    _ => 0.0,
                }
            },
            200_000,
        );
        assert!(t.done);
        let kinds: Vec<(Phase, usize)> = t.outcomes.iter().map(|o| (o.phase, o.point)).collect();
        use Phase::*;
        assert_eq!(
            kinds,
            [
                (Consolidate, 0),
                (PreShear, 0),
                (Relax, 0),
                (Shear, 0),
                (PreShear, 1),
                (Relax, 1),
                (Shear, 1)
            ]
        );
        assert!(
            t.outcomes.iter().all(|o| o.on_criterion),
            "{:?}",
            t.outcomes
        );
        for o in t.outcomes.iter().filter(|o| o.phase == PreShear) {
            assert!((o.shear_stress - 5000.0).abs() < 0.05 * 5000.0, "{o:?}");
        }
        for o in t.outcomes.iter().filter(|o| o.phase == Shear) {
            let sigma = [6000.0, 3000.0][o.point];
            assert!((o.normal_stress - sigma).abs() < 1e-6 * sigma);
            // the highest 10 mrad window mean lies within 3 % below the true peak
            let rel = (o.shear_stress - 0.6 * sigma).abs() / (0.6 * sigma);
            assert!(
                rel < 0.03,
                "peak {} against {}",
                o.shear_stress,
                0.6 * sigma
            );
            assert!(o.shear_stress < 0.6 * sigma + 1e-9);
        }
    }

    #[test]
    fn a_pre_shear_that_never_steadies_ends_at_its_largest_angle() {
        let t = drive(
            |phase, _, a| {
                if phase == Phase::PreShear {
                    1000.0 * (1.0 + 20.0 * a)
                } else {
                    100.0
                }
            },
            200_000,
        );
        let pre = t
            .outcomes
            .iter()
            .find(|o| o.phase == Phase::PreShear)
            .unwrap();
        // a linear rise of 20·w per window against 1 + 20a: relative change > 5 % until
        // a ≈ 0.15 rad; it steadies then, before max_angle
        assert!(pre.on_criterion);
        assert!(pre.angle > 0.1 && pre.angle < 0.25, "{pre:?}");
        // with a steeper rise it does not steady within 1 rad
        let t = drive(
            |phase, _, a| {
                if phase == Phase::PreShear {
                    1000.0 * (8.0 * a).exp()
                } else {
                    100.0
                }
            },
            200_000,
        );
        let pre = t
            .outcomes
            .iter()
            .find(|o| o.phase == Phase::PreShear)
            .unwrap();
        assert!(!pre.on_criterion);
        assert!((pre.angle - 1.0).abs() < 2e-3, "{pre:?}");
    }

    #[test]
    fn the_stresses_are_torque_and_load_over_the_head() {
        let t = ShearTest::new(0, 0.012, spec(), 0.03);
        // a uniform τ over a disk of radius R gives T = 2πR³τ/3
        let tau = 1234.0;
        let torque = 2.0 * PI * 0.012f64.powi(3) * tau / 3.0;
        assert!((t.shear_stress_of(torque) - tau).abs() < 1e-9);
        assert!((t.area() - PI * 1.44e-4).abs() < 1e-15);
    }
}
