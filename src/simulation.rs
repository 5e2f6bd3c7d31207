//! A simulation being driven: the built app and its scenario, with the operations the
//! run driver, the bench and the tests step it through (prime, step, settle, split,
//! restart files, bed measurements: surface, packing, residual motion).

use crate::app::{build, BuiltApp};
use crate::io::write_atomic;
use crate::run::RunOptions;
use crate::scenario::{LoadedScenario, SettleSpec};
use bevy_ecs::prelude::*;
use powdersim_systems::bed::{self, BedState};
use powdersim_systems::checks::Halt;
use powdersim_systems::components::{Mass, Particle, Position, Radius, Velocity};
use powdersim_systems::neighbour::system::ContactLists;
use powdersim_systems::resources::Priming;
use powdersim_systems::restart;
use powdersim_systems::sets::Step;
use powdersim_systems::settle::{BedLevel, Compaction, SettleEnd, SettleWatch};
use powdersim_systems::Vec3;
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

    /// Builds the app for a scenario with `tester` in place of the scenario's own.
    pub fn with_tester(
        loaded: LoadedScenario,
        tester: Option<&dyn crate::testers::Tester>,
    ) -> Result<Self, crate::scenario::ScenarioError> {
        Ok(Simulation {
            built: crate::app::build_with(&loaded, tester)?,
            loaded,
        })
    }

    /// Builds the app for a scenario whose fill was cut off, from the restart file of
    /// its last fill checkpoint (see [`crate::app::build_from`]).
    pub fn resuming_fill(
        loaded: LoadedScenario,
        tester: Option<&dyn crate::testers::Tester>,
        checkpoint: (&Path, &restart::RestartFile),
    ) -> Result<Self, crate::scenario::ScenarioError> {
        Ok(Simulation {
            built: crate::app::build_from(&loaded, tester, Some(checkpoint))?,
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
    /// threshold (after `min_time`) and, with `compaction_rate`, the bed surface has
    /// stopped moving over the compaction window; or until `max_time` passes.
    pub fn settle(&mut self, spec: &SettleSpec, opts: &RunOptions) -> SettleOutcome {
        let no_checkpoints = |_: &mut Simulation, _: &SettleProgress| Ok(());
        // without checkpoints nothing can fail
        self.settle_resumable(spec, opts, None, None, no_checkpoints)
            .unwrap_or_else(|_| unreachable!("a settle without checkpoints cannot fail"))
    }

    /// [`Simulation::settle`] continued from `from` (a settle cut off at a checkpoint;
    /// None starts it), calling `checkpoint` every `every` settle steps and once more
    /// when it is interrupted, so that a run stopped during its fill goes on from there.
    /// A checkpoint's error ends the settle with it.
    pub fn settle_resumable(
        &mut self,
        spec: &SettleSpec,
        opts: &RunOptions,
        from: Option<SettleProgress>,
        every: Option<u64>,
        mut checkpoint: impl FnMut(&mut Simulation, &SettleProgress) -> anyhow::Result<()>,
    ) -> anyhow::Result<SettleOutcome> {
        let dt = self.built.dt;
        let check_every = ((spec.check_interval / dt).round() as u64).max(1);
        let max_steps = (spec.max_time / dt).ceil() as u64;
        let compaction = spec.compaction_rate.map(|rate| Compaction {
            rate,
            window: spec.compaction_window,
        });
        // min_time on the step grid, so the check is step ≥ ceil(min_time / dt)
        let min_time = (spec.min_time / dt).ceil() * dt;
        let mut progress = from.unwrap_or_else(|| SettleProgress {
            step: 0,
            mean_kinetic_energy: None,
            watch: SettleWatch::new(spec.mean_kinetic_energy, min_time, compaction),
        });
        let bar = progress_bar(opts.progress, max_steps, "settling");
        bar.set_position(progress.step);
        let mut ended_by = SettleEnd::MaxTime;
        let mut failed = None;
        crate::workers::with_workers_polling(|| {
            while progress.step < max_steps {
                self.step();
                progress.step += 1;
                if opts.interrupt.load(Ordering::Relaxed) || self.halted().is_some() {
                    ended_by = SettleEnd::Interrupted;
                    if self.halted().is_none() {
                        // an interrupted settle is a sound state to go on from
                        failed = checkpoint(self, &progress).err();
                    }
                    break;
                }
                if progress.step.is_multiple_of(check_every) {
                    let ke = self.mean_kinetic_energy();
                    progress.mean_kinetic_energy = Some(ke);
                    let level = progress
                        .watch
                        .needs_surface()
                        .then(|| self.bed_level())
                        .flatten();
                    let end = progress.watch.check(progress.step as f64 * dt, ke, level);
                    bar.set_position(progress.step);
                    bar.set_message(match progress.watch.last_rate() {
                        Some(r) => format!("mean KE {ke:.2e} J, compacting {:.2} %/s", 1e2 * r),
                        None => format!("mean KE {ke:.2e} J"),
                    });
                    if let Some(e) = end {
                        ended_by = e;
                        break;
                    }
                }
                if every.is_some_and(|k| progress.step.is_multiple_of(k)) {
                    if let Err(e) = checkpoint(self, &progress) {
                        failed = Some(e);
                        ended_by = SettleEnd::Interrupted;
                        break;
                    }
                }
            }
        });
        bar.finish_and_clear();
        if let Some(e) = failed {
            return Err(e);
        }
        Ok(SettleOutcome {
            ended_by,
            time: progress.step as f64 * dt,
            mean_kinetic_energy: self
                .mean_kinetic_energy()
                .min(progress.mean_kinetic_energy.unwrap_or(f64::INFINITY)),
            compaction_rate: progress.watch.last_rate(),
        })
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

    /// Removes the particles that wall body `index`'s mesh would overlap or enclose at
    /// `pose` (a tool put into the bed); returns how many (0 for an analytic wall).
    pub fn remove_particles_taken_by(
        &mut self,
        index: u16,
        pose: &powdersim_systems::walls::Pose,
    ) -> usize {
        use powdersim_systems::walls::{WallBody, WallGeometry};
        let w = self.world();
        let mesh = w
            .query::<&WallBody>()
            .iter(w)
            .find(|b| b.index == index)
            .and_then(|b| match &b.geometry {
                WallGeometry::Mesh(m) => Some(m.clone()),
                WallGeometry::Analytic(_) => None,
            });
        let Some(mesh) = mesh else {
            return 0;
        };
        let mut scratch = powdersim_systems::geometry::ContactScratch::default();
        let mut hits = Vec::new();
        let doomed: Vec<Entity> = w
            .query::<(Entity, &Position, &Radius)>()
            .iter(w)
            .filter(|(_, x, r)| {
                mesh.takes_sphere(
                    pose.inverse_transform_point(x.0),
                    r.0,
                    &mut scratch,
                    &mut hits,
                )
            })
            .map(|(e, _, _)| e)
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

    /// (centre, radius, velocity) of every particle.
    pub fn bed_particles(&mut self) -> Vec<(Vec3, f64, Vec3)> {
        let w = self.world();
        w.query::<(&Position, &Radius, &Velocity)>()
            .iter(w)
            .map(|(x, r, v)| (x.0, r.0, v.0))
            .collect()
    }

    /// The robust bed surface ([`powdersim_systems::bed::bed_surface`]), m; None
    /// without particles.
    pub fn bed_surface(&mut self) -> Option<f64> {
        let spheres: Vec<(Vec3, f64)> = self.bed_particles().iter().map(|p| (p.0, p.1)).collect();
        bed::bed_surface(&spheres)
    }

    /// The robust surface and the bed's depth below it (down to the lowest particle
    /// bottom), m; None without particles.
    pub fn bed_level(&mut self) -> Option<BedLevel> {
        let spheres: Vec<(Vec3, f64)> = self.bed_particles().iter().map(|p| (p.0, p.1)).collect();
        let surface = bed::bed_surface(&spheres)?;
        Some(BedLevel {
            surface,
            depth: surface - bed::lowest_bottom(&spheres)?,
        })
    }

    /// The bed's surface, highest top, packing (in a vessel of cross-section `area` with
    /// its floor at `floor`) and residual motion; None without particles.
    pub fn bed_state(&mut self, area: f64, floor: f64) -> Option<BedState> {
        bed::measure(&self.bed_particles(), area, floor)
    }

    /// The pose of the wall body named `name`, if there is one.
    pub fn wall_pose(&mut self, name: &str) -> Option<powdersim_systems::walls::Pose> {
        let w = self.world();
        let mut q = w.query::<(
            &powdersim_systems::walls::WallBody,
            &powdersim_systems::walls::Pose,
        )>();
        q.iter(w).find(|(b, _)| b.name == name).map(|(_, p)| *p)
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

/// How a fill's settle ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SettleOutcome {
    /// The criterion that ended it.
    pub ended_by: SettleEnd,
    /// Settling time, s.
    pub time: f64,
    /// Mean kinetic energy per particle at the end, J.
    pub mean_kinetic_energy: f64,
    /// Compaction rate over the last compaction window (the surface's speed over the
    /// bed's depth), 1/s (None without the compaction criterion).
    pub compaction_rate: Option<f64>,
}

/// How far a settle has gone: what a run stopped during its fill continues from.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SettleProgress {
    /// Settle steps done.
    pub step: u64,
    /// Mean kinetic energy per particle at the latest check, J (None before the first).
    pub mean_kinetic_energy: Option<f64>,
    /// The criteria and the surface heights seen so far.
    pub watch: SettleWatch,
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
