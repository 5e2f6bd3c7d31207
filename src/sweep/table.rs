//! The sweep's table: one row per run from its folder's state, written as DIR/sweep.csv
//! and DIR/sweep.md (atomically).

use super::plan::{value_text, PlannedRun};
use super::state::{read_record, read_state, RunState};
use crate::io::write_atomic;
use serde_json::Value;
use std::path::Path;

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
