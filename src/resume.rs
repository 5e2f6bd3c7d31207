//! Continuing a run that was killed or interrupted: `powdersim run SCENARIO --out DIR
//! --resume` (the same scenario and `--set` as the first start) continues from
//! DIR/restart.json.
//!
//! The restart file holds the particles, contacts, walls and clock; what the driver and
//! the tester gathered up to that step is in DIR/run_state.json, written before each
//! restart file: the steps and wall time so far, the tester's state
//! ([`crate::testers::Tester::save_state`]: the FT4's samples, its blade-arrival and
//! wedging records and the bed it started with), the log's cadence and the rows already
//! in log.csv, the guards' counts and the fill's report.
//! It keeps the states of the last two restart writes, so a run killed between writing
//! the two files still finds the state of the restart file it has. A resumed run's log
//! rows, FT4 series and final state equal an uninterrupted run's bit for bit
//! (tests/resume.rs); summary.json lists where it was resumed.

use crate::guards::GuardResume;
use crate::io::write_atomic;
use crate::run::FillReport;
use crate::scenario::ScenarioError;
use crate::testers::{Fields, Tester};
use bevy_ecs::prelude::World;
use powdersim_systems::resources::SimTime;
use powdersim_systems::stats::LogSeries;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::path::Path;

/// The file name, beside restart.json.
pub const RUN_STATE: &str = "run_state.json";
/// [`RunStateFile::format`].
pub const FORMAT: &str = "powdersim-run-state";

/// Where a run was resumed.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
pub struct ResumedFrom {
    /// Simulated time of the restart file, s.
    pub time_s: f64,
    /// Steps of the main run done by then.
    pub step: u64,
}

/// The driver's state at one restart write: its own part and the tester's.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RunState {
    /// `SimTime::step` of the restart file this state belongs to.
    pub sim_step: u64,
    /// What the run driver holds.
    #[serde(flatten)]
    pub driver: DriverState,
    /// The log's next row time, s.
    pub log_next: f64,
    /// See [`powdersim_systems::stats::LogSeries::last_row_time`].
    pub log_last_row_time: Option<f64>,
    /// What the tester gathered ([`Tester::save_state`]), beside the driver's fields.
    #[serde(flatten)]
    pub tester: Fields,
}

/// run_state.json.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RunStateFile {
    /// Always [`FORMAT`].
    pub format: String,
    /// The scenario the run was started with (a resume with another is refused).
    pub scenario: Value,
    /// The states of the last two restart writes, oldest first.
    pub states: Vec<RunState>,
}

/// What the run driver holds (the rest of a [`RunState`] is read from the world).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct DriverState {
    /// Steps of the main run done.
    pub steps: u64,
    /// Σ particles × steps of the main run.
    pub particle_steps: f64,
    /// Wall time of the main run's stepping so far, s.
    pub wall_seconds: f64,
    /// (wall seconds, particle-steps) when the blade met the bed (FT4), if it has.
    #[serde(default)]
    pub blade_in_bed_from: Option<(f64, f64)>,
    /// Particles at the start of the main run.
    pub particles_initial: usize,
    /// The shortest collision time the run was started with, s.
    pub t_col: Option<f64>,
    /// Rows in log.csv (after its header).
    pub log_rows: u64,
    /// The fill's report (None when the run did not fill).
    pub fill: Option<FillReport>,
    /// The guards' state.
    pub guards: GuardResume,
    /// Earlier resumes.
    pub resumed_from: Vec<ResumedFrom>,
}

/// The run's state now: the driver's part, the tester's and the log's.
pub fn capture(world: &World, tester: Option<&dyn Tester>, d: DriverState) -> RunState {
    let log = world.resource::<LogSeries>();
    RunState {
        sim_step: world.resource::<SimTime>().step,
        driver: d,
        log_next: log.next,
        log_last_row_time: log.last_row_time,
        tester: tester.map(|t| t.save_state(world)).unwrap_or_default(),
    }
}

/// Puts the tester's and the log's saved state back into the world of a resumed run.
pub fn restore_world(
    world: &mut World,
    s: &RunState,
    tester: Option<&dyn Tester>,
) -> Result<(), ScenarioError> {
    if let Some(t) = tester {
        t.restore_state(world, &s.tester).map_err(|e| {
            ScenarioError(format!(
                "{RUN_STATE}: {e} (the file is damaged or from another version: run again from the start)"
            ))
        })?;
    }
    let mut log = world.resource_mut::<LogSeries>();
    log.next = s.log_next;
    log.last_row_time = s.log_last_row_time;
    log.rows.clear();
    Ok(())
}

/// Adds `state` (keeping the one before it) and writes the file atomically.
pub fn write(
    dir: &Path,
    scenario: &Value,
    file: &mut Option<RunStateFile>,
    state: RunState,
) -> anyhow::Result<()> {
    let f = file.get_or_insert_with(|| RunStateFile {
        format: FORMAT.into(),
        scenario: scenario.clone(),
        states: Vec::new(),
    });
    keep_last_two(&mut f.states, state);
    write_atomic(&dir.join(RUN_STATE), &serde_json::to_vec(f)?)?;
    Ok(())
}

/// Adds `state` to `states`, keeping the one before it: a kill between a state file and
/// its restart file still finds the state of the restart file on disk.
pub fn keep_last_two<T>(states: &mut Vec<T>, state: T) {
    states.push(state);
    if states.len() > 2 {
        states.remove(0);
    }
}

/// Reads DIR/run_state.json for a restart file at `sim_step`, checking that it belongs
/// to `scenario`; errors name the file and the fix.
pub fn read(
    dir: &Path,
    scenario: &Value,
    sim_step: u64,
) -> Result<(RunStateFile, RunState), ScenarioError> {
    let path = dir.join(RUN_STATE);
    let fix = "run it again from the start without --resume";
    let text = std::fs::read(&path).map_err(|e| {
        ScenarioError(format!(
            "{}: cannot read the run state: {e} (--resume continues a run whose folder has restart.json and run_state.json, \
             i.e. one started with output.restart_interval set; {fix})",
            path.display()
        ))
    })?;
    let file: RunStateFile = serde_json::from_slice(&text).map_err(|e| {
        ScenarioError(format!(
            "{}: not a valid run state: {e} ({fix})",
            path.display()
        ))
    })?;
    check_origin(
        &path,
        (&file.format, FORMAT),
        (&file.scenario, scenario),
        fix,
    )?;
    let state = file
        .states
        .iter()
        .rev()
        .find(|s| s.sim_step == sim_step)
        .cloned();
    match state {
        Some(s) => Ok((file, s)),
        None => Err(ScenarioError(format!(
            "{}: no state for the restart file's step {sim_step} (it has {:?}; {fix})",
            path.display(),
            file.states.iter().map(|s| s.sim_step).collect::<Vec<_>>()
        ))),
    }
}

/// Checks that the state file at `path` has the `(found, expected)` format and was
/// written by a run of `(stored, scenario)`: the same scenario as the one resumed. Errors
/// name the file, the first field that differs and `fix`.
pub fn check_origin(
    path: &Path,
    (format, expected): (&str, &str),
    (stored, scenario): (&Value, &Value),
    fix: &str,
) -> Result<(), ScenarioError> {
    if format != expected {
        return Err(ScenarioError(format!(
            "{}: format {format:?} is not {expected:?} ({fix})",
            path.display()
        )));
    }
    if stored != scenario {
        let field = first_difference(stored, scenario).unwrap_or_default();
        return Err(ScenarioError(format!(
            "{}: the run was started with another scenario (first difference at {field}): resume with the same \
             scenario file and --set options as the first start, or {fix}",
            path.display()
        )));
    }
    Ok(())
}

/// The path of the first field where two JSON values differ, e.g. `time.duration`.
pub fn first_difference(a: &Value, b: &Value) -> Option<String> {
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            let mut keys: Vec<&String> = x.keys().chain(y.keys()).collect();
            keys.sort();
            keys.dedup();
            keys.into_iter().find_map(|k| match (x.get(k), y.get(k)) {
                (Some(p), Some(q)) => first_difference(p, q).map(|d| {
                    if d.is_empty() {
                        k.clone()
                    } else {
                        format!("{k}.{d}")
                    }
                }),
                _ => Some(k.clone()),
            })
        }
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => {
            x.iter().zip(y).enumerate().find_map(|(i, (p, q))| {
                first_difference(p, q)
                    .map(|d| format!("[{i}]{}", if d.is_empty() { d } else { format!(".{d}") }))
            })
        }
        _ => (a != b).then(String::new),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_first_difference_is_named_by_its_path() {
        let a = serde_json::json!({"time": {"dt": 1, "duration": 2}, "walls": [{"name": "a"}, {"name": "b"}]});
        let mut b = a.clone();
        assert_eq!(first_difference(&a, &b), None);
        b["time"]["duration"] = 3.into();
        assert_eq!(first_difference(&a, &b).as_deref(), Some("time.duration"));
        let mut c = a.clone();
        c["walls"][1]["name"] = "c".into();
        assert_eq!(first_difference(&a, &c).as_deref(), Some("walls.[1].name"));
    }
}
