//! A simulation being driven: the built app and its scenario, with the operations the
//! run driver, the bench and the tests step it through (prime, step, settle, split,
//! restart files, bed measurements).

use crate::app::{build, BuiltApp};
use crate::io::write_atomic;
use crate::run::RunOptions;
use crate::scenario::{LoadedScenario, SettleSpec};
use bevy_ecs::prelude::*;
use powdersim_systems::checks::Halt;
use powdersim_systems::components::{Mass, Particle, Position, Radius, Velocity};
use powdersim_systems::neighbour::system::ContactLists;
use powdersim_systems::resources::Priming;
use powdersim_systems::restart;
use powdersim_systems::sets::Step;
use std::path::Path;
use std::sync::atomic::Ordering;

/// A simulation being driven.
pub struct Simulation {
    /// The app.
    pub built: BuiltApp,
    /// The scenario.
    pub loaded: LoadedScenario,
}

impl Simulation {
    /// Builds the app for a scenario.
    pub fn new(loaded: LoadedScenario) -> Result<Self, crate::scenario::ScenarioError> {
        Ok(Simulation {
            built: build(&loaded)?,
            loaded,
        })
    }

    /// The world.
    pub fn world(&mut self) -> &mut World {
        self.built.app.world_mut()
    }

    /// Evaluates forces at the current state without advancing (Verlet needs F(t0)).
    pub fn prime(&mut self) {
        let w = self.world();
        w.resource_mut::<Priming>().0 = true;
        w.run_schedule(Step);
        w.resource_mut::<Priming>().0 = false;
    }

    /// Runs one step.
    #[inline]
    pub fn step(&mut self) {
        self.world().run_schedule(Step);
    }

    /// Number of particles.
    pub fn particle_count(&mut self) -> usize {
        let w = self.world();
        w.query::<&Particle>().iter(w).count()
    }

    /// Mean kinetic energy per particle (translation + rotation), J.
    pub fn mean_kinetic_energy(&mut self) -> f64 {
        let w = self.world();
        let mut q = w.query::<(
            &Mass,
            &Radius,
            &Velocity,
            &powdersim_systems::components::AngularVelocity,
        )>();
        let (mut n, mut e) = (0usize, 0.0);
        for (m, r, v, om) in q.iter(w) {
            n += 1;
            e += powdersim_systems::stats::kinetic_energy(m, r.0, v.0, om.0);
        }
        if n == 0 {
            0.0
        } else {
            e / n as f64
        }
    }

    /// Writes a restart file atomically.
    pub fn write_restart(&mut self, path: &Path) -> anyhow::Result<()> {
        let name = self.loaded.scenario.name.clone();
        let file = restart::capture(self.world(), &name);
        let text = serde_json::to_vec(&file)?;
        write_atomic(path, &text)?;
        Ok(())
    }

    /// Halt message set by a guard, if any.
    pub fn halted(&mut self) -> Option<String> {
        self.world().resource::<Halt>().0.clone()
    }

    /// Settles a fill: steps until the mean kinetic energy per particle falls below the
    /// threshold (after `min_time`) or `max_time` passes.
    pub fn settle(&mut self, spec: &SettleSpec, opts: &RunOptions) -> (String, f64, f64) {
        let dt = self.built.dt;
        let check_every = ((spec.check_interval / dt).round() as u64).max(1);
        let max_steps = (spec.max_time / dt).ceil() as u64;
        let min_steps = (spec.min_time / dt).ceil() as u64;
        let bar = progress_bar(opts.progress, max_steps, "settling");
        let mut step = 0u64;
        let mut ended_by = "max_time".to_string();
        let mut ke = f64::INFINITY;
        crate::workers::with_workers_polling(|| {
            while step < max_steps {
                self.step();
                step += 1;
                if opts.interrupt.load(Ordering::Relaxed) || self.halted().is_some() {
                    ended_by = "interrupted".into();
                    break;
                }
                if step.is_multiple_of(check_every) {
                    ke = self.mean_kinetic_energy();
                    bar.set_position(step);
                    bar.set_message(format!("mean KE {ke:.2e} J"));
                    if step >= min_steps && ke < spec.mean_kinetic_energy {
                        ended_by = "kinetic_energy".into();
                        break;
                    }
                }
            }
        });
        bar.finish_and_clear();
        (
            ended_by,
            step as f64 * dt,
            self.mean_kinetic_energy().min(ke),
        )
    }

    /// Removes particles whose centre is above `height`; returns how many.
    pub fn split(&mut self, height: f64) -> usize {
        let w = self.world();
        let doomed: Vec<Entity> = w
            .query::<(Entity, &Position)>()
            .iter(w)
            .filter(|(_, x)| x.0.z > height)
            .map(|(e, _)| e)
            .collect();
        for e in &doomed {
            w.despawn(*e);
        }
        w.resource_mut::<ContactLists>().dirty = true;
        doomed.len()
    }

    /// Total mass of the particles, kg.
    pub fn particle_mass(&mut self) -> f64 {
        let w = self.world();
        w.query::<&Mass>().iter(w).map(|m| m.mass).sum()
    }

    /// Height of the highest particle top, m.
    pub fn bed_top(&mut self) -> f64 {
        let w = self.world();
        w.query::<(&Position, &Radius)>()
            .iter(w)
            .map(|(x, r)| x.0.z + r.0)
            .fold(f64::NEG_INFINITY, f64::max)
    }
}

/// A progress bar for `len` steps labelled `what` (hidden when `show` is false).
pub(crate) fn progress_bar(show: bool, len: u64, what: &str) -> indicatif::ProgressBar {
    if !show {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(len);
    bar.set_style(
        indicatif::ProgressStyle::with_template(&format!(
            "{what} [{{bar:30}}] {{percent:>3}}% {{per_sec}} steps, ETA {{eta}} {{msg}}"
        ))
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar
}
