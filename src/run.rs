//! The run driver: fill and settle, split, the main run with a progress bar, log and
//! timing files, restart files on cadence, at the end and on Ctrl-C, and summary.json.

use crate::io::write_atomic;
use crate::outputs::RunOutputs;
use crate::scenario::{LoadedScenario, ParticleSource};
use bevy_ecs::prelude::*;
use powdersim_plugins::EnabledPlugins;
use powdersim_systems::components::Particle;
use powdersim_systems::neighbour::system::ContactLists;
use powdersim_systems::output::OutputError;
use powdersim_systems::resources::{Counters, Integrator, PhysicsSettings, Priming, SimTime};
use powdersim_systems::stats::LogSeries;
use powdersim_systems::timing::{StageTimings, STAGE_NAMES};
use serde::Serialize;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

pub use crate::simulation::Simulation;
use crate::simulation::{progress_bar, SettleProgress};

/// Options of one run.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Output folder.
    pub out: PathBuf,
    /// Show a progress bar.
    pub progress: bool,
    /// Set when the run should stop (Ctrl-C).
    pub interrupt: Arc<AtomicBool>,
}

/// What ended the fill's settling.
#[derive(Clone, Debug, Serialize, serde::Deserialize, PartialEq)]
pub struct FillReport {
    /// "kinetic_energy", "kinetic_energy+compaction" (both criteria of
    /// `particles.settle` with `compaction_rate`), "max_time" or "interrupted".
    pub ended_by: String,
    /// Settling time, s.
    pub settle_time: f64,
    /// Mean kinetic energy per particle at the end, J.
    pub mean_kinetic_energy: f64,
    /// Compaction rate over the last compaction window at the end (the surface's speed
    /// over the bed's depth), 1/s (None without the compaction criterion).
    pub compaction_rate: Option<f64>,
    /// Particles removed by the split.
    pub removed_by_split: usize,
    /// Particles after the split.
    pub particles: usize,
    /// Height of the highest particle top after the split, m.
    pub bed_top: f64,
    /// Bed surface after the split (mean over columns of the highest top), m.
    pub bed_surface: Option<f64>,
    /// The restart file written after the fill.
    pub restart: String,
    /// Settle times of the fill checkpoints the fill was continued from (after a stop
    /// during the fill), s.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub resumed_at: Vec<f64>,
}

/// The console line on the fill: what ended its settle, when, and the bed it left.
pub fn fill_line(f: &FillReport) -> String {
    let rate = f
        .compaction_rate
        .map(|r| format!(", compacting {:.2} %/s", 1e2 * r))
        .unwrap_or_default();
    let surface = f
        .bed_surface
        .map(|h| format!(", bed surface {:.2} mm", 1e3 * h))
        .unwrap_or_default();
    format!(
        "fill: settle ended by {} after {:.3} s (mean KE {:.2e} J{rate}){surface}, highest top {:.2} mm",
        f.ended_by,
        f.settle_time,
        f.mean_kinetic_energy,
        1e3 * f.bed_top
    )
}

/// summary.json.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    /// Scenario name.
    pub scenario: String,
    /// "completed", "interrupted" or "failed: ...".
    pub status: String,
    /// Particles at the start of the main run.
    pub particles_initial: usize,
    /// Particles at the end.
    pub particles_final: usize,
    /// Particles that left the domain (whole run).
    pub particles_lost: u64,
    /// Steps of the main run.
    pub steps: u64,
    /// Time step, s.
    pub dt: f64,
    /// Shortest collision time, s.
    pub t_col: Option<f64>,
    /// dt / t_col.
    pub dt_over_t_col: Option<f64>,
    /// Simulated time of the main run, s.
    pub simulated_time: f64,
    /// Wall time of the main run's stepping, s.
    pub wall_seconds: f64,
    /// particles × steps / wall seconds of the main run.
    pub particle_steps_per_second: f64,
    /// particle-steps / wall seconds from the blade's arrival at the bed (FT4) to the end,
    /// the part of an FT4 run that `powdersim bench --scene` measures.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub blade_in_bed_particle_steps_per_second: Option<f64>,
    /// Rayon threads.
    pub threads: usize,
    /// Largest overlap / (Ri + Rj) of the run.
    pub max_overlap_ratio: f64,
    /// Neighbour-list builds.
    pub neighbour_builds: u64,
    /// Enabled plugins.
    pub plugins: Vec<String>,
    /// The fill, if the run made one.
    pub fill: Option<FillReport>,
    /// What the run-time guards saw.
    pub guards: crate::guards::GuardReport,
    /// The final restart file.
    pub restart: String,
    /// The tester's figures (the FT4's flow energies, the collision probe's restitution),
    /// at summary.json's top level.
    #[serde(flatten)]
    pub tester: crate::testers::Fields,
    /// The lines the CLI prints for the tester; not in summary.json.
    #[serde(skip)]
    pub tester_console: Vec<String>,
    /// Where the run was resumed (`run --resume`), in order; absent when it ran through.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub resumed_from: Vec<crate::resume::ResumedFrom>,
    /// (VTK frames, EnSight steps) written; not in summary.json (its format is fixed).
    #[serde(skip)]
    pub visual_frames: (usize, usize),
}

/// The run status for a visual output that could not be written.
fn output_failure(e: &OutputError) -> String {
    format!("failed: output: {e} (the run stopped there; restart from restart.json once fixed)")
}

/// Runs a scenario to the end (or to an interrupt) and writes every output into
/// `opts.out`. Returns the summary.
pub fn run(loaded: LoadedScenario, opts: &RunOptions) -> anyhow::Result<Summary> {
    run_from(loaded, opts, Start::Fresh, None)
}

/// [`run`] with a tester that is not in the registry ([`crate::testers`]): a tester
/// written in a program of one's own, or tried in a test, before it gets its line in
/// `register_testers!`. It takes the place of the scenario's `tester` section (leave
/// that out); its [`Tester::validate`](crate::testers::Tester::validate) problems refuse
/// the run as the scenario's own would.
pub fn run_with_tester(
    loaded: LoadedScenario,
    opts: &RunOptions,
    tester: &dyn crate::testers::Tester,
) -> anyhow::Result<Summary> {
    let problems = tester.validate(&loaded.scenario);
    if !problems.is_empty() {
        return Err(crate::scenario::ScenarioError(format!(
            "{}: {}",
            loaded.path.display(),
            problems.join("; ")
        ))
        .into());
    }
    run_from(loaded, opts, Start::Fresh, Some(tester))
}

/// Continues the run in `opts.out` from its restart.json and run_state.json
/// ([`crate::resume`]); `loaded` must be the scenario it was started with.
pub fn resume(mut loaded: LoadedScenario, opts: &RunOptions) -> anyhow::Result<Summary> {
    let restart = opts.out.join("restart.json");
    if !restart.exists() && crate::fill_checkpoint::exists(&opts.out) {
        // stopped during its fill, after a fill checkpoint: the settle goes on from it
        let started_with = serde_json::to_value(&loaded.scenario)?;
        let fill = crate::fill_checkpoint::read(&opts.out, &started_with)?;
        powdersim_systems::output::remove_temporary_files(&opts.out)?;
        return run_from(loaded, opts, Start::Fill(Box::new(fill)), None);
    }
    // a summary that says "interrupted" without a restart file: stopped during its fill
    let interrupted_in_fill = || {
        std::fs::read_to_string(opts.out.join("summary.json"))
            .ok()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
            .is_some_and(|v| v["status"] == "interrupted")
    };
    if !restart.exists() && (!opts.out.join("summary.json").exists() || interrupted_in_fill()) {
        // stopped before its first restart file (or never started): nothing to continue
        // from, so the run starts again from the beginning
        eprintln!(
            "note: {} has no restart file yet (the run was stopped before its first one): running it from the start",
            opts.out.display()
        );
        return run(loaded, opts);
    }
    let file = crate::restart_file::read_restart(&restart).map_err(|e| {
        anyhow::anyhow!("{e} (--resume continues from the run folder's restart.json)")
    })?;
    let started_with = serde_json::to_value(&loaded.scenario)?;
    let (states, state) = crate::resume::read(&opts.out, &started_with, file.time.step)?;
    // the temporary file of an atomic write the kill cut off
    powdersim_systems::output::remove_temporary_files(&opts.out)?;
    // absolute: a relative path in particles: Restart(...) is read against the scenario's
    // folder, and --out is relative to the current one
    let restart = std::path::absolute(&restart).unwrap_or(restart);
    loaded.scenario.particles = ParticleSource::Restart(restart.display().to_string());
    // the step the run was made with (a CollisionFraction or Stable step worked out
    // from the restart's particles could differ from the one worked out from the fill)
    loaded.scenario.time.dt = crate::scenario::DtSpec::Fixed(file.time.dt);
    run_from(
        loaded,
        opts,
        Start::Main(Box::new((states, state, started_with))),
        None,
    )
}

/// A resumed run's saved state and the scenario it was started with.
type Resumed = (
    crate::resume::RunStateFile,
    crate::resume::RunState,
    serde_json::Value,
);

/// Where a run starts.
enum Start {
    /// From the scenario.
    Fresh,
    /// From the last fill checkpoint of a run stopped during its fill.
    Fill(Box<crate::fill_checkpoint::FillResume>),
    /// From the restart file of a run stopped in its main run.
    Main(Box<Resumed>),
}

/// [`run`], or the continuation of a stopped run from its state (`start`).
fn run_from(
    loaded: LoadedScenario,
    opts: &RunOptions,
    start: Start,
    custom_tester: Option<&dyn crate::testers::Tester>,
) -> anyhow::Result<Summary> {
    let (resumed, mut fill_from) = match start {
        Start::Fresh => (None, None),
        Start::Fill(f) => (None, Some(*f)),
        Start::Main(m) => (Some(*m), None),
    };
    std::fs::create_dir_all(&opts.out).map_err(|e| {
        anyhow::anyhow!(
            "{}: cannot create the output folder: {e} (choose a writable --out)",
            opts.out.display()
        )
    })?;
    let started_with = match &resumed {
        Some((_, _, s)) => s.clone(),
        None => serde_json::to_value(&loaded.scenario)?,
    };
    let scenario = loaded.scenario.clone();
    let tester = custom_tester.or_else(|| crate::testers::of(&scenario));
    let mut sim = match &fill_from {
        Some(f) => Simulation::resuming_fill(loaded, tester, (&f.restart_path, &f.restart))?,
        None => Simulation::with_tester(loaded, tester)?,
    };
    let dt = sim.built.dt;
    let mut log_file = match (&resumed, &fill_from) {
        (Some((_, s, _)), _) => LogWriter::resume(&opts.out.join("log.csv"), s.driver.log_rows)?,
        (None, Some(f)) => {
            let mut log = sim.world().resource_mut::<LogSeries>();
            log.next = f.state.log_next;
            log.last_row_time = f.state.log_last_row_time;
            log.rows.clear();
            LogWriter::resume(&opts.out.join("log.csv"), f.state.log_rows)?
        }
        (None, None) => LogWriter::create(&opts.out.join("log.csv"))?,
    };
    let restart_every = scenario
        .output
        .restart_interval
        .map(|i| ((i / dt).round() as u64).max(1));
    let (mut states_file, resumed) = match resumed {
        Some((f, s, _)) => (Some(f), Some(s)),
        None => (None, None),
    };

    // Fill, settle, split.
    let mut fill = resumed.as_ref().and_then(|s| s.driver.fill.clone());
    // Ctrl-C during the fill: the bed is not settled, so the main run does not start and
    // no restart file is written; the settle's checkpoint is (a --resume goes on
    // settling from it)
    let mut fill_interrupted = false;
    if let ParticleSource::Fill(f) = &scenario.particles {
        if fill_from.is_none()
            && sim.world().resource::<PhysicsSettings>().integrator == Integrator::Verlet
        {
            sim.prime();
        }
        sim.world()
            .insert_resource(powdersim_systems::walls::stage::HoldKinematics(true));
        let mut fill_states = fill_from.as_ref().map(|f| f.file.clone());
        let resumed_at: Vec<f64> = fill_from
            .as_ref()
            .map(|f| {
                let mut at = f.state.resumed_at.clone();
                at.push(f.state.settle.step as f64 * dt);
                at
            })
            .unwrap_or_default();
        let from = fill_from.take().map(|f| f.state.settle);
        let settle_checkpoint = |sim: &mut Simulation, progress: &SettleProgress| {
            log_file.drain(sim.world())?;
            let w = sim.world();
            let log = w.resource::<LogSeries>();
            let state = crate::fill_checkpoint::FillState {
                sim_step: w.resource::<SimTime>().step,
                settle: progress.clone(),
                log_rows: log_file.rows,
                log_next: log.next,
                log_last_row_time: log.last_row_time,
                resumed_at: resumed_at.clone(),
            };
            crate::fill_checkpoint::write_state(&opts.out, &started_with, &mut fill_states, state)?;
            sim.write_restart(&opts.out.join(crate::fill_checkpoint::FILL_RESTART))
        };
        let settled =
            sim.settle_resumable(&f.settle, opts, from, restart_every, settle_checkpoint)?;
        fill_interrupted = opts.interrupt.load(Ordering::Relaxed);
        let (removed, path) = if fill_interrupted {
            // the bed stays as it was cut off, in the fill checkpoint
            log_file.drain(sim.world())?;
            (0, opts.out.join(crate::fill_checkpoint::FILL_RESTART))
        } else {
            (
                finish_fill(&mut sim, &mut log_file, f.split_height, &opts.out, dt)?,
                opts.out.join("fill.restart.json"),
            )
        };
        let particles = sim.particle_count();
        let (bed_top, bed_surface) = (sim.bed_top(), sim.bed_surface());
        let report = FillReport {
            ended_by: settled.ended_by.name().into(),
            settle_time: settled.time,
            mean_kinetic_energy: settled.mean_kinetic_energy,
            compaction_rate: settled.compaction_rate,
            removed_by_split: removed,
            particles,
            bed_top,
            bed_surface,
            restart: path.display().to_string(),
            resumed_at,
        };
        if opts.progress {
            println!("{}", fill_line(&report));
        }
        fill = Some(report);
    } else if !sim.built.from_restart
        && sim.world().resource::<PhysicsSettings>().integrator == Integrator::Verlet
    {
        sim.prime();
    }

    // Main run.
    let mut particles_initial = sim.particle_count();
    if let Some(t) = tester {
        t.main_run_starts(&mut sim);
    }
    // splits the tester asks for (an FT4 programme's, after conditioning), in time order
    let mut splits: std::collections::VecDeque<(f64, f64)> = tester
        .map(|t| t.splits(sim.world()).into())
        .unwrap_or_default();
    let mut resumed_from = Vec::new();
    if let Some(s) = &resumed {
        particles_initial = s.driver.particles_initial;
        crate::resume::restore_world(sim.world(), s, tester)?;
        // the splits up to the restart's time were done before it was written
        let t = sim.world().resource::<SimTime>().t;
        splits.retain(|&(at, _)| at > t);
        resumed_from = s.driver.resumed_from.clone();
        resumed_from.push(crate::resume::ResumedFrom {
            time_s: t,
            step: s.driver.steps,
        });
    }
    let steps_total = (scenario.time.duration / dt).round() as u64;
    let bar = progress_bar(opts.progress, steps_total, "running");
    let restart_path = opts.out.join("restart.json");
    sim.world().insert_resource(StageTimings::default());
    let mut outputs = match &resumed {
        // the VTK and EnSight series continue from the restart's step
        Some(_) => {
            let t = sim
                .world()
                .resource::<powdersim_systems::resources::SimTime>()
                .t;
            RunOutputs::resume(
                sim.world(),
                &opts.out,
                &scenario.output,
                (dt, steps_total),
                t,
            )?
        }
        None => RunOutputs::start(sim.world(), &opts.out, &scenario.output, dt, steps_total)?,
    };
    let start = Instant::now();
    let mut status = "completed".to_string();
    // a visual output that cannot be written stops the run, but the state is sound
    let mut output_failed = false;
    let mut steps = resumed.as_ref().map_or(0, |s| s.driver.steps);
    let mut guards = crate::guards::RunGuards::new(&scenario, &mut sim);
    if let Some(s) = &resumed {
        guards.restore(&s.driver.guards);
    }
    guards.checkpoint(&mut sim);
    let entering: Vec<&str> = scenario
        .walls
        .iter()
        .filter(|w| w.after_fill && fill.is_some())
        .map(|w| w.name.as_str())
        .collect();
    if let (false, Some(f)) = (entering.is_empty(), &fill) {
        guards.first_step_hint = Some(format!(
            "the tools entering after the fill ({}) may have been placed into the bed, whose top is at {:.4e} m: \
             start them above it",
            entering.join(", "),
            f.bed_top
        ));
    }
    let mut particle_steps = resumed.as_ref().map_or(0.0, |s| s.driver.particle_steps);
    // (wall seconds, particle-steps) when the blade met the bed
    let mut blade_in_bed_from = resumed.as_ref().and_then(|s| s.driver.blade_in_bed_from);
    let wall_before = resumed.as_ref().map_or(0.0, |s| s.driver.wall_seconds);
    let mut n_now = sim.particle_count();
    let t_col = match &resumed {
        Some(s) => s.driver.t_col,
        None => sim.built.t_col,
    };
    // the driver's state and then the restart file of the same step
    let mut checkpoint =
        |sim: &mut Simulation,
         log_file: &mut LogWriter,
         guards: &crate::guards::RunGuards,
         (steps, particle_steps, blade_in_bed_from): (u64, f64, Option<(f64, f64)>)|
         -> anyhow::Result<()> {
            log_file.drain(sim.world())?;
            let state = crate::resume::capture(
                sim.world(),
                tester,
                crate::resume::DriverState {
                    steps,
                    particle_steps,
                    blade_in_bed_from,
                    wall_seconds: wall_before + start.elapsed().as_secs_f64(),
                    particles_initial,
                    t_col,
                    log_rows: log_file.rows,
                    fill: fill.clone(),
                    guards: guards.resume_state(),
                    resumed_from: resumed_from.clone(),
                },
            );
            crate::resume::write(&opts.out, &started_with, &mut states_file, state)?;
            sim.write_restart(&restart_path)?;
            // the main run goes on from its own restart file now
            crate::fill_checkpoint::remove(&opts.out).map_err(|e| {
                anyhow::anyhow!(
                    "{}: cannot remove the fill checkpoint: {e}",
                    opts.out.display()
                )
            })
        };
    // the other workers poll for the step's parallel loops instead of sleeping
    if fill_interrupted {
        status = "interrupted".into();
        eprintln!(
            "note: interrupted during the fill: the bed as it is now is in {} (not restart.json: an unsettled bed is no start for the main run); --resume goes on settling it",
            opts.out.join(crate::fill_checkpoint::FILL_RESTART).display()
        );
    }
    // the main run's steps (none after an interrupted fill)
    let steps_to_run = if fill_interrupted { steps } else { steps_total };
    crate::workers::with_workers_polling(|| -> anyhow::Result<()> {
        while steps < steps_to_run {
            sim.step();
            steps += 1;
            particle_steps += n_now as f64;
            if splits
                .front()
                .is_some_and(|&(t, _)| sim.world().resource::<SimTime>().t >= t)
            {
                let (_, h) = splits.pop_front().unwrap_or_default();
                sim.split(h);
                if let Some(t) = tester {
                    t.after_split(&mut sim);
                }
                n_now = sim.particle_count();
            }
            if steps.is_multiple_of(256) {
                n_now = sim.particle_count();
                bar.set_position(steps);
                let t = sim.world().resource::<SimTime>().t;
                bar.set_message(format!("t = {t:.4} s, {n_now} particles"));
                log_file.drain(sim.world())?;
                if tester.is_some_and(|t| t.finished(sim.world())) {
                    break;
                }
                if blade_in_bed_from.is_none() && tester.is_some_and(|t| t.tool_in_bed(sim.world()))
                {
                    blade_in_bed_from =
                        Some((wall_before + start.elapsed().as_secs_f64(), particle_steps));
                }
            }
            if let Some(msg) = sim.halted().or_else(|| guards.after_step(&mut sim, steps)) {
                status = format!("failed: {msg}");
                break;
            }
            if opts.interrupt.load(Ordering::Relaxed) {
                status = "interrupted".into();
                break;
            }
            if let Err(e) = outputs.after_step(sim.world(), steps) {
                (status, output_failed) = (output_failure(&e), true);
                break;
            }
            if restart_every.is_some_and(|k| steps.is_multiple_of(k)) {
                // the frames up to this step are on disk before the restart file that a
                // resumed run continues them from
                if let Err(e) = outputs.flush() {
                    (status, output_failed) = (output_failure(&e), true);
                    break;
                }
                checkpoint(
                    &mut sim,
                    &mut log_file,
                    &guards,
                    (steps, particle_steps, blade_in_bed_from),
                )?;
            }
        }
        Ok(())
    })?;
    let wall = wall_before + start.elapsed().as_secs_f64();
    bar.finish_and_clear();
    let visual_frames = match outputs.finish() {
        Ok(counts) => counts,
        Err(e) => {
            if !output_failed && !status.starts_with("failed") {
                (status, output_failed) = (output_failure(&e), true);
            }
            (0, 0)
        }
    };
    let context = |status: &str| format!("the run ended with status '{status}'");
    // the last restart file (and its state) before the final log row, so that a run
    // resumed from it logs what an uninterrupted run logs
    if fill_interrupted {
        // the fill checkpoint is what it goes on from (above)
    } else if !status.starts_with("failed") || output_failed {
        let written = checkpoint(
            &mut sim,
            &mut log_file,
            &guards,
            (steps, particle_steps, blade_in_bed_from),
        );
        if let Err(e) = written {
            if !output_failed {
                return Err(e);
            }
            status = format!("{status}; the restart file could not be written either: {e:#}");
        }
    } else if let Some(p) = guards.write_before_failure(&restart_path)? {
        status = format!("{status}; the last good state is in {}", p.display());
    }
    sim.world()
        .run_system_cached(powdersim_systems::stats::log_final_row)
        .map_err(|e| anyhow::anyhow!("internal error logging the final state: {e}"))?;
    log_file
        .drain(sim.world())
        .map_err(|e| e.context(context(&status)))?;
    write_timings(sim.world(), &opts.out.join("timing.csv"), wall)
        .map_err(|e| e.context(context(&status)))?;
    let tester_report = match tester {
        Some(t) => t.report(&mut sim, &opts.out)?,
        None => Default::default(),
    };
    let w = sim.world();
    let counters = *w.resource::<Counters>();
    let time = *w.resource::<SimTime>();
    let plugins = w
        .get_resource::<EnabledPlugins>()
        .map(|p| p.0.clone())
        .unwrap_or_default();
    let particles_final = w.query::<&Particle>().iter(w).count();
    let summary = Summary {
        tester: tester_report.fields,
        tester_console: tester_report.console,
        scenario: scenario.name.clone(),
        status,
        particles_initial,
        particles_final,
        particles_lost: counters.particles_lost,
        steps,
        dt,
        t_col,
        dt_over_t_col: t_col.map(|t| dt / t),
        simulated_time: time.t,
        wall_seconds: wall,
        particle_steps_per_second: if wall > 0.0 {
            particle_steps / wall
        } else {
            0.0
        },
        blade_in_bed_particle_steps_per_second: blade_in_bed_from
            .filter(|&(w, _)| wall > w)
            .map(|(w, ps)| (particle_steps - ps) / (wall - w)),
        threads: rayon::current_num_threads(),
        max_overlap_ratio: counters.max_overlap_ratio,
        neighbour_builds: counters.neighbour_builds,
        plugins,
        fill,
        restart: restart_path.display().to_string(),
        guards: guards.report,
        resumed_from,
        visual_frames,
    };
    write_atomic(
        &opts.out.join("summary.json"),
        &serde_json::to_vec_pretty(&summary)?,
    )
    .map_err(|e| e.context(context(&summary.status)))?;
    Ok(summary)
}

/// After a settle: the split, the clock back to zero for the main run, the bed written
/// to `out`/fill.restart.json and the tools that enter after the fill spawned. Returns
/// how many particles the split removed.
fn finish_fill(
    sim: &mut Simulation,
    log_file: &mut LogWriter,
    split_height: Option<f64>,
    out: &Path,
    dt: f64,
) -> anyhow::Result<usize> {
    sim.world()
        .insert_resource(powdersim_systems::walls::stage::HoldKinematics(false));
    let removed = split_height.map(|h| sim.split(h)).unwrap_or(0);
    // the fill's own clock restarts at zero for the main run
    {
        let w = sim.world();
        let mut t = w.resource_mut::<SimTime>();
        t.t = 0.0;
        t.step = 0;
        let mut log = w.resource_mut::<LogSeries>();
        log.next = 0.0;
        log.last_row_time = None;
    }
    log_file.drain(sim.world())?;
    // a step so the store and lists reflect the split before capturing
    sim.world().resource_mut::<Priming>().0 = true;
    sim.step();
    sim.world().resource_mut::<Priming>().0 = false;
    sim.write_restart(&out.join("fill.restart.json"))?;
    // tools that enter onto the settled bed (a blade lowered from above)
    let pending = std::mem::take(&mut sim.built.pending_walls);
    let physics = *sim.world().resource::<PhysicsSettings>();
    for (i, body) in pending {
        let loaded = sim.loaded.clone();
        crate::app::spawn_wall(sim.world(), &loaded, i, body, &physics, dt)?;
    }
    sim.world().resource_mut::<ContactLists>().dirty = true;
    Ok(removed)
}

/// Appends log rows to log.csv as they are produced.
struct LogWriter {
    file: std::io::BufWriter<std::fs::File>,
    path: PathBuf,
    /// Rows written after the header.
    rows: u64,
}

impl LogWriter {
    fn create(path: &Path) -> anyhow::Result<Self> {
        let f = std::fs::File::create(path).map_err(|e| {
            anyhow::anyhow!(
                "{}: cannot create the log file: {e} (choose a writable --out)",
                path.display()
            )
        })?;
        let mut file = std::io::BufWriter::new(f);
        writeln!(
            file,
            "time_s,particles,particles_lost,contacts,mean_overlap_over_diameter,max_overlap_over_diameter,mean_speed_m_s,mean_spin_rad_s,kinetic_energy_J,bed_surface_m"
        )?;
        Ok(LogWriter {
            file,
            path: path.to_path_buf(),
            rows: 0,
        })
    }

    /// Reopens a log for a resumed run, keeping its header and first `rows` rows (those
    /// written up to the restart file; the rest are logged again).
    fn resume(path: &Path, rows: u64) -> anyhow::Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| {
            anyhow::anyhow!(
                "{}: cannot read the log to resume it: {e} (run again from the start)",
                path.display()
            )
        })?;
        let kept: Vec<&str> = text.lines().take(rows as usize + 1).collect();
        if kept.len() != rows as usize + 1 {
            anyhow::bail!(
                "{}: has {} rows, but the run state says {rows} were written (run again from the start)",
                path.display(),
                kept.len().saturating_sub(1)
            );
        }
        let mut body = kept.join("\n");
        body.push('\n');
        crate::io::write_atomic(path, body.as_bytes())?;
        let f = std::fs::OpenOptions::new()
            .append(true)
            .open(path)
            .map_err(|e| anyhow::anyhow!("{}: cannot reopen the log: {e}", path.display()))?;
        Ok(LogWriter {
            file: std::io::BufWriter::new(f),
            path: path.to_path_buf(),
            rows,
        })
    }

    fn drain(&mut self, world: &mut World) -> anyhow::Result<()> {
        let rows = std::mem::take(&mut world.resource_mut::<LogSeries>().rows);
        for r in rows {
            writeln!(
                self.file,
                "{:.6},{},{},{},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e}",
                r.time,
                r.particles,
                r.particles_lost,
                r.contacts,
                r.mean_overlap_ratio,
                r.max_overlap_ratio,
                r.mean_speed,
                r.mean_spin,
                r.kinetic_energy,
                r.bed_surface
            )
            .map_err(|e| {
                anyhow::anyhow!("{}: write failed: {e} (disk full?)", self.path.display())
            })?;
            self.rows += 1;
        }
        self.file.flush().map_err(|e| {
            anyhow::anyhow!("{}: write failed: {e} (disk full?)", self.path.display())
        })?;
        Ok(())
    }
}

fn write_timings(world: &mut World, path: &Path, wall: f64) -> anyhow::Result<()> {
    let t = world.resource::<StageTimings>().clone();
    let mut s = String::from("stage,seconds,fraction_of_stepping\n");
    for (name, d) in STAGE_NAMES.iter().zip(t.total.iter()) {
        let secs = d.as_secs_f64();
        s.push_str(&format!(
            "{name},{secs:.6},{:.4}\n",
            if wall > 0.0 { secs / wall } else { 0.0 }
        ));
    }
    write_atomic(path, s.as_bytes())?;
    Ok(())
}
