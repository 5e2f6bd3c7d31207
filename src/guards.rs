//! Run-time guards of the main run: overlaps beyond a warning level (warned once,
//! counted) or a stop level (the run fails), energy growth in an undamped system under
//! gfx (warned), and an in-memory snapshot of the last good state, written as a restart
//! file when the run fails (a NaN, an overlap stop), so it can be continued from before
//! the failure.

use crate::run::Simulation;
use crate::scenario::{GuardSpec, Scenario};
use powdersim_systems::components::{AngularVelocity, Mass, Position, Radius, Velocity};
use powdersim_systems::resources::{Counters, Gravity, Integrator, PhysicsSettings, SimTime};
use powdersim_systems::restart::{self, RestartFile};
use std::path::{Path, PathBuf};

/// Steps between snapshots of the last good state (and energy checks).
pub const SNAPSHOT_EVERY: u64 = 2000;
/// Relative growth of the total energy of an undamped gfx run that is warned.
pub const ENERGY_GROWTH_WARN: f64 = 0.01;

/// What the guards saw during a run (reported in summary.json).
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct GuardReport {
    /// Steps whose deepest contact was beyond `guards.overlap_warn`.
    pub overlap_warning_steps: u64,
    /// The first such step.
    pub first_overlap_warning_step: Option<u64>,
    /// Largest relative growth of the total energy seen (undamped gfx runs only).
    pub energy_growth: Option<f64>,
    /// The restart file written from the last good state when the run failed.
    pub restart_before_failure: Option<String>,
}

/// What of the guards' state a resumed run continues with.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct GuardResume {
    /// The total energy at the first check (undamped gfx runs).
    pub energy0: Option<f64>,
    /// Whether the energy warning was given.
    pub energy_warned: bool,
    /// The report so far.
    pub report: GuardReport,
}

/// The guards' state through one run.
pub struct RunGuards {
    spec: GuardSpec,
    undamped_gfx: bool,
    energy0: Option<f64>,
    energy_warned: bool,
    snapshot: Option<RestartFile>,
    /// Added to a stop in the first step (e.g. which tools entered onto the bed).
    pub first_step_hint: Option<String>,
    /// What has been seen so far.
    pub report: GuardReport,
}

impl RunGuards {
    /// The state a resumed run continues with.
    pub fn resume_state(&self) -> GuardResume {
        GuardResume {
            energy0: self.energy0,
            energy_warned: self.energy_warned,
            report: self.report.clone(),
        }
    }

    /// Continues from a saved state.
    pub fn restore(&mut self, r: &GuardResume) {
        self.energy0 = r.energy0;
        self.energy_warned = r.energy_warned;
        self.report = r.report.clone();
    }
}

/// Whether nothing in the scenario dissipates energy (every restitution 1, no friction,
/// no rolling resistance, no cohesion): its total energy should stay constant.
pub fn is_undamped(s: &Scenario) -> bool {
    !s.physics.cohesion
        && s.materials.values().all(|m| {
            m.restitution == 1.0 && m.mu == 0.0 && (!s.physics.rolling_resistance || m.mu_r == 0.0)
        })
        && s.pairs.iter().all(|p| {
            p.values.restitution.is_none_or(|e| e == 1.0) && p.values.mu.is_none_or(|m| m == 0.0)
        })
}

/// Total energy: kinetic (translation + rotation) plus gravitational potential, J. The
/// elastic energy of the contacts is left out (small in a dilute system).
pub fn total_energy(sim: &mut Simulation) -> f64 {
    let w = sim.world();
    let g = w
        .get_resource::<Gravity>()
        .map_or(Default::default(), |g| g.0);
    let mut q = w.query::<(&Mass, &Radius, &Position, &Velocity, &AngularVelocity)>();
    q.iter(w)
        .map(|(m, r, x, v, om)| {
            powdersim_systems::stats::kinetic_energy(m, r.0, v.0, om.0) - m.mass * g.dot(x.0)
        })
        .sum()
}

impl RunGuards {
    /// Guards for a run of `s`.
    pub fn new(s: &Scenario, sim: &mut Simulation) -> Self {
        let gfx = sim.world().resource::<PhysicsSettings>().integrator == Integrator::Gfx;
        RunGuards {
            spec: s.guards.clone(),
            undamped_gfx: gfx && is_undamped(s),
            energy0: None,
            energy_warned: false,
            snapshot: None,
            first_step_hint: None,
            report: GuardReport::default(),
        }
    }

    /// Checks the step just taken; returns why the run must stop, if it must.
    pub fn after_step(&mut self, sim: &mut Simulation, steps: u64) -> Option<String> {
        let (ratio, time) = {
            let w = sim.world();
            (
                w.resource::<Counters>().step_max_overlap_ratio,
                w.resource::<SimTime>().t,
            )
        };
        if ratio > self.spec.overlap_warn {
            self.report.overlap_warning_steps += 1;
            if self.report.first_overlap_warning_step.is_none() {
                self.report.first_overlap_warning_step = Some(steps);
                eprintln!(
                    "warning: at step {steps} (t = {time:.6e} s) a contact overlaps by {:.2} % of the diameter, beyond \
                     guards.overlap_warn = {:.2} %; every such step is counted in summary.json (guards.overlap_warning_steps)",
                    100.0 * ratio,
                    100.0 * self.spec.overlap_warn
                );
            }
        }
        if ratio > self.spec.overlap_stop {
            let hint = match (&self.first_step_hint, steps) {
                (Some(h), 1) => format!(" ({h})"),
                _ => String::new(),
            };
            return Some(format!(
                "at step {steps} (t = {time:.6e} s) a contact overlaps by {:.2} % of the diameter, beyond \
                 guards.overlap_stop = {:.2} %{hint}: reduce dt or the body speed, stiffen the material, or raise \
                 guards.overlap_stop if such overlaps are expected",
                100.0 * ratio,
                100.0 * self.spec.overlap_stop
            ));
        }
        if steps.is_multiple_of(SNAPSHOT_EVERY) {
            self.checkpoint(sim);
        }
        None
    }

    /// Keeps the current state as the last good one (if it is finite) and checks the
    /// energy of an undamped gfx run.
    pub fn checkpoint(&mut self, sim: &mut Simulation) {
        let name = sim.loaded.scenario.name.clone();
        let file = restart::capture(sim.world(), &name);
        if file.problem().is_none() {
            self.snapshot = Some(file);
        }
        if self.undamped_gfx {
            let e = total_energy(sim);
            let e0 = *self.energy0.get_or_insert(e);
            if e0 != 0.0 {
                let growth = (e - e0) / e0.abs();
                let worst = self.report.energy_growth.map_or(growth, |g| g.max(growth));
                self.report.energy_growth = Some(worst);
                if growth > ENERGY_GROWTH_WARN && !self.energy_warned {
                    self.energy_warned = true;
                    eprintln!(
                        "warning: the total energy of this undamped system has grown by {:.2} % under the gfx \
                         integrator (first order: it gains energy in every contact); use Verlet or a smaller dt",
                        100.0 * growth
                    );
                }
            }
        }
    }

    /// Writes the last good state next to `restart` as `<stem>.before_failure.json`;
    /// returns its path.
    pub fn write_before_failure(&mut self, restart: &Path) -> anyhow::Result<Option<PathBuf>> {
        let Some(file) = &self.snapshot else {
            return Ok(None);
        };
        let path = restart.with_extension("before_failure.json");
        crate::io::write_atomic(&path, &serde_json::to_vec(file)?)?;
        self.report.restart_before_failure = Some(path.display().to_string());
        Ok(Some(path))
    }
}
