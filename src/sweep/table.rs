//! The sweep's table: each run's state read from its folder (summary.json and the
//! sweep's own run record), written as DIR/sweep.csv and DIR/sweep.md (atomically).

use super::plan::{value_text, PlannedRun};
use crate::io::write_atomic;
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
/// since with their defaults compare equal), is the planned scenario.
fn stored_scenario_matches(run: &PlannedRun) -> bool {
    let Ok(bytes) = std::fs::read(run.dir.join(SCENARIO)) else {
        return false;
    };
    let Ok(stored) = serde_json::from_slice::<crate::scenario::Scenario>(&bytes) else {
        return false;
    };
    serde_json::to_value(&stored).ok().as_ref() == Some(&run.scenario)
}

/// One table row.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// The set's index.
    pub index: usize,
    /// The run's folder name.
    pub run: String,
    /// One cell per parameter column (None where the set does not give it).
    pub params: Vec<Option<Value>>,
    /// One cell per metric (None where the summary has no such field).
    pub metrics: Vec<Option<Value>>,
    /// Wall time of the whole run process, s (None before it ended).
    pub wall_s: Option<f64>,
    /// The status cell.
    pub status: String,
}

/// The whole table.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    /// Parameter columns, in order of first appearance.
    pub param_columns: Vec<String>,
    /// Metric columns.
    pub metric_columns: Vec<String>,
    /// Rows in set order.
    pub rows: Vec<Row>,
}

/// Looks up a dotted path in a JSON tree.
fn lookup<'a>(v: &'a Value, path: &str) -> Option<&'a Value> {
    path.split('.')
        .try_fold(v, |node, seg| node.get(seg))
        .filter(|v| !v.is_null())
}

/// Builds the table from every planned run's folder.
pub fn build(runs: &[PlannedRun], metrics: &[String]) -> Table {
    let mut param_columns: Vec<String> = Vec::new();
    for r in runs {
        for (p, _) in &r.set.params {
            if !param_columns.contains(p) {
                param_columns.push(p.clone());
            }
        }
    }
    let rows = runs
        .iter()
        .map(|r| {
            let state = read_state(r);
            let summary = match &state {
                RunState::Completed(s) | RunState::Stale(s) => Some(s),
                _ => None,
            };
            Row {
                index: r.set.index,
                run: r
                    .dir
                    .file_name()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_default(),
                params: param_columns
                    .iter()
                    .map(|c| {
                        r.set
                            .params
                            .iter()
                            .find(|(p, _)| p == c)
                            .map(|(_, v)| v.clone())
                    })
                    .collect(),
                metrics: metrics
                    .iter()
                    .map(|m| summary.and_then(|s| lookup(s, m)).cloned())
                    .collect(),
                wall_s: read_record(&r.dir).and_then(|rec| rec.wall_seconds),
                status: state.status(),
            }
        })
        .collect();
    Table {
        param_columns,
        metric_columns: metrics.to_vec(),
        rows,
    }
}

fn csv_cell(v: &str) -> String {
    if v.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", v.replace('"', "\"\""))
    } else {
        v.to_string()
    }
}

impl Table {
    /// The table as CSV: index, run, parameters, metrics (full precision), status.
    pub fn to_csv(&self) -> String {
        let mut head = vec!["index".to_string(), "run".to_string()];
        head.extend(self.param_columns.iter().cloned());
        head.extend(self.metric_columns.iter().cloned());
        head.push("wall_s".into());
        head.push("status".into());
        let mut s = head
            .iter()
            .map(|h| csv_cell(h))
            .collect::<Vec<_>>()
            .join(",");
        s.push('\n');
        for r in &self.rows {
            let mut cells = vec![r.index.to_string(), r.run.clone()];
            let text = |v: &Option<Value>| v.as_ref().map(value_text).unwrap_or_default();
            cells.extend(r.params.iter().map(text));
            cells.extend(r.metrics.iter().map(text));
            cells.push(r.wall_s.map(|w| format!("{w:.3}")).unwrap_or_default());
            cells.push(r.status.clone());
            s.push_str(
                &cells
                    .iter()
                    .map(|c| csv_cell(c))
                    .collect::<Vec<_>>()
                    .join(","),
            );
            s.push('\n');
        }
        s
    }

    /// The table as markdown, under a heading with the sweep's name and counts.
    pub fn to_markdown(&self, name: &str, description: &str, base: &str) -> String {
        let done = self.rows.iter().filter(|r| r.status == "completed").count();
        let failed = self
            .rows
            .iter()
            .filter(|r| r.status.starts_with("failed"))
            .count();
        let mut s = format!("# Sweep {name}\n\n");
        if !description.is_empty() {
            s.push_str(&format!("{description}\n\n"));
        }
        s.push_str(&format!(
            "Base scenario `{base}`; {} runs: {done} completed, {failed} failed, {} other.\n\n",
            self.rows.len(),
            self.rows.len() - done - failed
        ));
        let mut head = vec!["#".to_string()];
        head.extend(self.param_columns.iter().map(|c| format!("`{c}`")));
        head.extend(self.metric_columns.iter().map(|m| metric_label(m)));
        head.push("wall (s)".into());
        head.push("status".into());
        s.push_str(&format!("| {} |\n", head.join(" | ")));
        s.push_str(&format!("|{}\n", "---|".repeat(head.len())));
        for r in &self.rows {
            let mut cells = vec![r.index.to_string()];
            let text = |v: &Option<Value>| match v {
                None => "—".to_string(),
                Some(Value::Number(n)) => {
                    n.as_f64().map(fmt_number).unwrap_or_else(|| n.to_string())
                }
                Some(other) => value_text(other),
            };
            // parameters as written in the sweep file, metrics to four digits
            cells.extend(
                r.params
                    .iter()
                    .map(|v| v.as_ref().map(value_text).unwrap_or_else(|| "—".into())),
            );
            cells.extend(r.metrics.iter().map(text));
            cells.push(
                r.wall_s
                    .map(|w| format!("{w:.1}"))
                    .unwrap_or_else(|| "—".into()),
            );
            cells.push(r.status.clone());
            let cells: Vec<String> = cells
                .iter()
                .map(|c| c.replace('|', "\\|").replace('\n', " "))
                .collect();
            s.push_str(&format!("| {} |\n", cells.join(" | ")));
        }
        s
    }

    /// Writes DIR/sweep.csv and DIR/sweep.md, each atomically (temporary file, rename).
    pub fn write(
        &self,
        dir: &Path,
        name: &str,
        description: &str,
        base: &str,
    ) -> anyhow::Result<()> {
        std::fs::create_dir_all(dir).map_err(|e| {
            anyhow::anyhow!(
                "{}: cannot create the sweep folder: {e} (choose a writable `out`)",
                dir.display()
            )
        })?;
        write_atomic(&dir.join("sweep.csv"), self.to_csv().as_bytes())?;
        write_atomic(
            &dir.join("sweep.md"),
            self.to_markdown(name, description, base).as_bytes(),
        )?;
        Ok(())
    }
}

/// A readable column head for the usual metrics, the field name otherwise.
fn metric_label(m: &str) -> String {
    match m {
        "bfe_mJ" => "BFE (mJ)".into(),
        "bfe_thesis_formula_mJ" => "BFE, thesis eq. 3.8 (mJ)".into(),
        "se_mJ_per_g" => "SE (mJ/g)".into(),
        "wall_seconds" => "stepping wall (s)".into(),
        "bed_mass_g" => "bed (g)".into(),
        other => format!("`{other}`"),
    }
}

/// Four significant digits, integers as integers.
pub fn fmt_number(x: f64) -> String {
    if x.fract() == 0.0 && x.abs() < 1e12 {
        return format!("{x:.0}");
    }
    let a = x.abs();
    if (1e-3..1e6).contains(&a) {
        let decimals = (3 - a.log10().floor() as i32).max(0) as usize;
        format!("{x:.decimals$}")
    } else {
        format!("{x:.3e}")
    }
}
