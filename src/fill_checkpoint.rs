//! Checkpoints of a fill that is still settling, so that a run stopped during its fill
//! (Ctrl-C, a kill, a lost node) goes on from there with `--resume` instead of pouring
//! again: the thesis bed at 6.5e-7 s settles for about an hour on one thread.
//!
//! Every `output.restart_interval` of the settle (and when it is interrupted) the run
//! writes the bed to `fill_checkpoint.restart.json` and, just before it, the settle's
//! progress and the log's cadence to `fill_state.json` (the last two states, as
//! run_state.json keeps them, so a kill between the two writes still finds the state
//! of the restart file on disk). Once the main run has written its own restart file the
//! two are removed. A fill resumed from them ends as the uninterrupted fill, bit for bit
//! (tests/fill_resume.rs).

use crate::io::write_atomic;
use crate::scenario::ScenarioError;
use crate::simulation::SettleProgress;
use powdersim_systems::restart::RestartFile;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::path::{Path, PathBuf};

/// The bed of the last fill checkpoint, in the run folder.
pub const FILL_RESTART: &str = "fill_checkpoint.restart.json";
/// The settle's state of the last two fill checkpoints, in the run folder.
pub const FILL_STATE: &str = "fill_state.json";
/// [`FillStateFile::format`].
pub const FORMAT: &str = "powdersim-fill-state";

/// The settle's state at one fill checkpoint.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct FillState {
    /// `SimTime::step` of the restart file this state belongs to.
    pub sim_step: u64,
    /// How far the settle has gone.
    pub settle: SettleProgress,
    /// Rows in log.csv (after its header) at the checkpoint.
    pub log_rows: u64,
    /// The log's next row time, s.
    pub log_next: f64,
    /// See [`powdersim_systems::stats::LogSeries::last_row_time`].
    pub log_last_row_time: Option<f64>,
    /// Settle times of the earlier checkpoints the fill was continued from, s.
    #[serde(default)]
    pub resumed_at: Vec<f64>,
}

/// fill_state.json.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct FillStateFile {
    /// Always [`FORMAT`].
    pub format: String,
    /// The scenario the run was started with (a resume with another is refused).
    pub scenario: Value,
    /// The states of the last two checkpoints, oldest first.
    pub states: Vec<FillState>,
}

/// A fill cut off at a checkpoint: what a resumed run starts from.
pub struct FillResume {
    /// Path of the checkpoint's restart file.
    pub restart_path: PathBuf,
    /// The bed at the checkpoint.
    pub restart: RestartFile,
    /// The settle's state at the checkpoint.
    pub state: FillState,
    /// The state file, to go on adding checkpoints to.
    pub file: FillStateFile,
}

/// Whether `dir` holds a fill checkpoint (both files).
pub fn exists(dir: &Path) -> bool {
    dir.join(FILL_RESTART).exists() && dir.join(FILL_STATE).exists()
}

/// Adds `state` (keeping the one before it) and writes fill_state.json atomically.
pub fn write_state(
    dir: &Path,
    scenario: &Value,
    file: &mut Option<FillStateFile>,
    state: FillState,
) -> anyhow::Result<()> {
    let f = file.get_or_insert_with(|| FillStateFile {
        format: FORMAT.into(),
        scenario: scenario.clone(),
        states: Vec::new(),
    });
    crate::resume::keep_last_two(&mut f.states, state);
    write_atomic(&dir.join(FILL_STATE), &serde_json::to_vec(f)?)?;
    Ok(())
}

/// Reads the fill checkpoint in `dir` for a run of `scenario` (as started); errors
/// name the file and the fix.
pub fn read(dir: &Path, scenario: &Value) -> Result<FillResume, ScenarioError> {
    let fix = "remove it, or the run folder, to run the scenario again from the start";
    let restart_path = dir.join(FILL_RESTART);
    let restart = crate::restart_file::read_restart(&restart_path)
        .map_err(|e| ScenarioError(format!("{e} (a fill checkpoint; {fix})")))?;
    let path = dir.join(FILL_STATE);
    let text = std::fs::read(&path).map_err(|e| {
        ScenarioError(format!(
            "{}: cannot read the fill's state: {e} ({fix})",
            path.display()
        ))
    })?;
    let file: FillStateFile = serde_json::from_slice(&text).map_err(|e| {
        ScenarioError(format!(
            "{}: not a valid fill state: {e} ({fix})",
            path.display()
        ))
    })?;
    crate::resume::check_origin(
        &path,
        (&file.format, FORMAT),
        (&file.scenario, scenario),
        fix,
    )?;
    let step = restart.time.step;
    let state = file
        .states
        .iter()
        .rev()
        .find(|s| s.sim_step == step)
        .cloned()
        .ok_or_else(|| {
            ScenarioError(format!(
                "{}: no state for the fill checkpoint's step {step} (it has {:?}; {fix})",
                path.display(),
                file.states.iter().map(|s| s.sim_step).collect::<Vec<_>>()
            ))
        })?;
    Ok(FillResume {
        restart_path,
        restart,
        state,
        file,
    })
}

/// Removes the fill checkpoint from `dir` (the main run has its own restart file now).
pub fn remove(dir: &Path) -> std::io::Result<()> {
    for name in [FILL_RESTART, FILL_STATE] {
        match std::fs::remove_file(dir.join(name)) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(e),
            _ => {}
        }
    }
    Ok(())
}
