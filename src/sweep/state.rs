//! Each run's state on disk, read from its folder: summary.json (written by the run),
//! run.json (the sweep's record) and scenario.json (what it was started with). The skip
//! rule of a resumed sweep lives here: a completed run whose scenario is unchanged is
//! skipped; an interrupted or unfinished one whose folder holds restart.json and
//! run_state.json (or a fill checkpoint) for the planned scenario is continued from them (`run --resume`, bit
//! for bit the uninterrupted run: tests/resume.rs); any other is rerun from the start.
//! The restart cadence (`output.restart_interval`) is left out of the comparison: it
//! never changes a result, so adding it to a study keeps the rungs already completed.

use super::plan::PlannedRun;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::path::Path;

/// The sweep's record of one run, `run.json` in its folder.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct RunRecord {
    /// "running", "completed", "failed" or "interrupted".
    pub status: String,
    /// Why it failed (the run's error or its last lines of stderr).
    pub error: Option<String>,
    /// The run's exit code, when it ended.
    pub exit_code: Option<i32>,
    /// Wall time of the whole run process (fill, settle and test), s.
    #[serde(default)]
    pub wall_seconds: Option<f64>,
}

/// File names inside a run folder.
pub const SUMMARY: &str = "summary.json";
/// The sweep's run record.
pub const RECORD: &str = "run.json";
/// The effective scenario the run was started with.
pub const SCENARIO: &str = "scenario.json";

/// A run's state on disk.
#[derive(Clone, Debug, PartialEq)]
pub enum RunState {
    /// No folder yet.
    Pending,
    /// Started and not finished: running elsewhere, or its process was killed.
    Unfinished,
    /// summary.json says "completed" and the stored scenario matches the plan.
    Completed(Value),
    /// summary.json says "completed" but the scenario changed since (rerun on resume).
    Stale(Value),
    /// Failed, with the error.
    Failed(String),
    /// Stopped by Ctrl-C (summary "interrupted"); rerun on resume.
    Interrupted,
}

impl RunState {
    /// The table's status cell.
    pub fn status(&self) -> String {
        match self {
            RunState::Pending => "pending".into(),
            RunState::Unfinished => "unfinished".into(),
            RunState::Completed(_) => "completed".into(),
            RunState::Stale(_) => "stale (scenario changed; rerun)".into(),
            RunState::Failed(e) => format!("failed: {e}"),
            RunState::Interrupted => "interrupted".into(),
        }
    }

    /// Whether a resumed sweep skips this run.
    pub fn is_done(&self) -> bool {
        matches!(self, RunState::Completed(_))
    }
}

fn read_json(path: &Path) -> Option<Value> {
    serde_json::from_slice(&std::fs::read(path).ok()?).ok()
}

/// The sweep's record of a run (`run.json`), if it has one.
pub fn read_record(dir: &Path) -> Option<RunRecord> {
    serde_json::from_slice(&std::fs::read(dir.join(RECORD)).ok()?).ok()
}

/// Reads a run's state. The skip rule lives here: a run is done when its summary.json
/// parses, says "completed", and the scenario it ran equals the planned one.
pub fn read_state(run: &PlannedRun) -> RunState {
    if !run.dir.exists() {
        return RunState::Pending;
    }
    let summary = read_json(&run.dir.join(SUMMARY));
    let status = summary
        .as_ref()
        .and_then(|s| s.get("status"))
        .and_then(Value::as_str)
        .map(str::to_string);
    let record = read_record(&run.dir);
    match (status.as_deref(), summary) {
        (Some("completed"), Some(s)) => {
            if stored_scenario_matches(run) {
                RunState::Completed(s)
            } else {
                RunState::Stale(s)
            }
        }
        (Some(st), _) if st.starts_with("failed") => {
            RunState::Failed(st.trim_start_matches("failed: ").to_string())
        }
        _ => match record {
            Some(r) if r.status == "failed" => {
                RunState::Failed(r.error.unwrap_or_else(|| "unknown error".into()))
            }
            Some(r) if r.status == "interrupted" => RunState::Interrupted,
            _ if status.as_deref() == Some("interrupted") => RunState::Interrupted,
            _ => RunState::Unfinished,
        },
    }
}

/// Whether the run folder's scenario.json, read with today's schema (so fields added
/// since with their defaults compare equal), is the planned scenario, the restart
/// cadence aside.
fn stored_scenario_matches(run: &PlannedRun) -> bool {
    let Ok(bytes) = std::fs::read(run.dir.join(SCENARIO)) else {
        return false;
    };
    let Ok(stored) = serde_json::from_slice::<crate::scenario::Scenario>(&bytes) else {
        return false;
    };
    let without_cadence = |v: &Value| {
        let mut v = v.clone();
        if let Some(o) = v.get_mut("output").and_then(Value::as_object_mut) {
            o.remove("restart_interval");
        }
        v
    };
    serde_json::to_value(&stored)
        .ok()
        .is_some_and(|s| without_cadence(&s) == without_cadence(&run.scenario))
}

/// Whether an unfinished run can be continued (`run --resume`) rather than rerun: its
/// folder has restart.json and run_state.json (or, stopped during its fill, a fill
/// checkpoint: [`crate::fill_checkpoint`]) and it ran exactly the planned scenario.
pub fn is_resumable(run: &PlannedRun) -> bool {
    let scenario_same = std::fs::read(run.dir.join(SCENARIO))
        .ok()
        .and_then(|b| serde_json::from_slice::<Value>(&b).ok())
        .is_some_and(|s| s == run.scenario);
    let has_state = (run.dir.join("restart.json").exists()
        && run.dir.join(crate::resume::RUN_STATE).exists())
        || crate::fill_checkpoint::exists(&run.dir);
    scenario_same
        && has_state
        && !matches!(read_state(run), RunState::Completed(_) | RunState::Stale(_))
}
