//! The compressibility test's plugin: the step sequence on the piston's servo, the
//! piston samples and the end of each hold.

use super::analysis::hold_settled;
use super::{HoldSpec, ReferenceHeight};
use bevy_app::{App, Plugin};
use bevy_ecs::prelude::*;
use powdersim_systems::resources::SimTime;
use powdersim_systems::sets::{Step, StepSet};
use powdersim_systems::walls::servo::{record_servo_loads, ServoBody};
use powdersim_systems::walls::WallBody;
use serde::{Deserialize, Serialize};

/// One piston sample.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PistonSample {
    /// Time, s.
    pub time: f64,
    /// Piston face height above the floor (the bed height under load), m.
    pub height: f64,
    /// Normal stress: the piston's load over the vessel's cross-section, Pa.
    pub stress: f64,
    /// Index of the step (0-based).
    pub step: usize,
}

/// The outcome of one step's hold.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct StepOutcome {
    /// Target normal stress, Pa.
    pub target_stress: f64,
    /// Mean stress over the hold's last window, Pa.
    pub measured_stress: f64,
    /// Mean piston height over that window, m.
    pub height: f64,
    /// How long the step was held, s.
    pub hold_time: f64,
    /// Whether the hold ended on its criterion (false: at `max_time`).
    pub settled: bool,
}

/// The test in progress (a resource; run_state.json keeps it for `--resume`).
#[derive(Resource, Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CompressionTest {
    /// Body index of the piston.
    pub piston: u16,
    /// Vessel cross-section, m².
    pub area: f64,
    /// Normal stresses of the steps, Pa.
    pub stresses: Vec<f64>,
    /// Hold criterion.
    pub hold: HoldSpec,
    /// Sampling interval, s.
    pub interval: f64,
    /// Piston face height before any travel, m.
    pub face_height: f64,
    /// Split height (or the highest top without a split), m.
    pub split_height: f64,
    /// Which height the volume change is measured from.
    pub reference: ReferenceHeight,
    /// Bed mass, kg.
    pub bed_mass: f64,
    /// Current step.
    pub step: usize,
    /// Time the current step began, s.
    pub step_start: f64,
    /// Time of the next sample, s.
    pub next_sample: f64,
    /// All samples.
    pub series: Vec<PistonSample>,
    /// The finished steps.
    pub outcomes: Vec<StepOutcome>,
    /// All steps done.
    pub done: bool,
}

impl CompressionTest {
    /// A test not yet started.
    pub fn new(
        piston: u16,
        area: f64,
        stresses: Vec<f64>,
        hold: HoldSpec,
        interval: f64,
        face_height: f64,
        reference: ReferenceHeight,
    ) -> Self {
        CompressionTest {
            piston,
            area,
            stresses,
            hold,
            interval,
            face_height,
            split_height: 0.0,
            reference,
            bed_mass: 0.0,
            step: 0,
            step_start: 0.0,
            next_sample: 0.0,
            series: Vec::new(),
            outcomes: Vec::new(),
            done: false,
        }
    }

    /// Starts the test at t = 0 on a bed split at `split` (m) of mass `mass`.
    pub fn start(&mut self, split: f64, mass: f64) {
        self.split_height = split;
        self.bed_mass = mass;
        self.step = 0;
        self.step_start = 0.0;
        self.next_sample = 0.0;
        self.series.clear();
        self.outcomes.clear();
        self.done = false;
    }

    /// The reference height h0, m (None while the first step is held, for `FirstStep`).
    pub fn initial_height(&self) -> Option<f64> {
        match self.reference {
            ReferenceHeight::Split => Some(self.split_height),
            ReferenceHeight::FirstStep => self.outcomes.first().map(|o| o.height),
        }
    }

    /// The target load of the current step, N.
    pub fn target_force(&self) -> f64 {
        self.stresses.get(self.step).copied().unwrap_or(0.0) * self.area
    }

    /// Takes a sample; ends the step if its hold is over. Returns whether it did.
    pub fn sample(&mut self, time: f64, travel: f64, load: f64) -> bool {
        let s = PistonSample {
            time,
            height: self.face_height - travel,
            stress: load / self.area,
            step: self.step,
        };
        self.series.push(s);
        let held = time - self.step_start;
        if held + 1e-12 < self.hold.min_time {
            return false;
        }
        // the series is in step order: this step's samples are its tail
        let first = self.series.partition_point(|p| p.step < self.step);
        let of_step = &self.series[first..];
        let window =
            &of_step[of_step.partition_point(|p| p.time < time - self.hold.window - 1e-12)..];
        let n = window.len() as f64;
        let mean_stress = window.iter().map(|p| p.stress).sum::<f64>() / n;
        let mean_height = window.iter().map(|p| p.height).sum::<f64>() / n;
        let heights: Vec<(f64, f64)> = of_step.iter().map(|p| (p.time, p.height)).collect();
        let target = self.stresses[self.step];
        let still =
            hold_settled(&heights, self.hold.window, self.hold.height_tolerance).unwrap_or(false);
        let on_target = (mean_stress - target).abs() <= self.hold.stress_tolerance * target;
        let settled = still && on_target;
        if !(settled || held + 1e-12 >= self.hold.max_time) {
            return false;
        }
        self.outcomes.push(StepOutcome {
            target_stress: target,
            measured_stress: mean_stress,
            height: mean_height,
            hold_time: held,
            settled,
        });
        self.step += 1;
        self.step_start = time;
        self.done = self.step >= self.stresses.len();
        true
    }
}

/// Adds the test and its system (after the servo loads are recorded).
pub struct CompressionTestPlugin {
    /// The test, not yet started.
    pub test: CompressionTest,
}

impl Plugin for CompressionTestPlugin {
    fn build(&self, app: &mut App) {
        powdersim_plugins::register_plugin_name(app, "ft4_compressibility");
        app.insert_resource(self.test.clone());
        app.add_systems(
            Step,
            run_compression_test
                .after(record_servo_loads)
                .in_set(StepSet::Statistics),
        );
    }
}

/// Samples the piston on cadence, ends holds and sets the next step's target load.
pub fn run_compression_test(
    time: Res<SimTime>,
    mut test: ResMut<CompressionTest>,
    mut q: Query<(&WallBody, &mut ServoBody)>,
) {
    let Some((_, mut servo)) = q.iter_mut().find(|(w, _)| w.index == test.piston) else {
        return; // the piston enters after the fill
    };
    if test.done {
        servo.state.target_force = 0.0;
        return;
    }
    servo.state.target_force = test.target_force();
    if time.t + 1e-12 < test.next_sample {
        return;
    }
    test.next_sample += test.interval;
    if test.sample(time.t, servo.state.travel, servo.state.load) {
        // the next step starts its servo afresh (no integral carried over)
        servo.state.target_force = test.target_force();
        servo.state.integral = 0.0;
    }
}
