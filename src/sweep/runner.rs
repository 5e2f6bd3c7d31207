//! Running a sweep: each set as a separate `powdersim run` process (same binary), one
//! after another or N at a time; finished runs are skipped; the table is rewritten
//! after every run.
//!
//! Why processes and not threads in this process: a run that panics, halts or leaks
//! cannot take the sweep down; each run gets its own rayon pool and Ctrl-C handler
//! exactly as `powdersim run` has them; and a run folder's `command.txt` repeats
//! the run by hand with exactly the code path the sweep used.

use super::plan::{describe, PlannedRun};
use super::state::{self, read_state, RunRecord, RunState, RECORD, SCENARIO, SUMMARY};
use crate::io::write_atomic;
use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// How a sweep's runs are executed.
#[derive(Clone, Debug)]
pub struct Executor {
    /// The `powdersim` binary that runs each set (`std::env::current_exe()` from the CLI).
    pub exe: PathBuf,
    /// The base scenario file.
    pub base: PathBuf,
    /// Runs at a time.
    pub jobs: usize,
    /// Rayon threads per run.
    pub threads: usize,
    /// Set by Ctrl-C: start no new run, forward the interrupt to the running ones.
    pub interrupt: Arc<AtomicBool>,
}

/// What one sweep invocation did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Outcome {
    /// Sets run by this invocation and completed.
    pub completed: usize,
    /// Sets skipped because they had completed before.
    pub skipped: usize,
    /// Sets that failed.
    pub failed: usize,
    /// Sets not started (Ctrl-C, `--max-runs`) or stopped by Ctrl-C: left for a resume.
    pub interrupted: usize,
}

/// Runs `todo` (sets not done yet), calling `after_each` (under a lock) after each run.
pub fn execute(ex: &Executor, todo: Vec<&PlannedRun>, after_each: &(dyn Fn() + Sync)) -> Outcome {
    let total = todo.len();
    let queue = Mutex::new(todo.into_iter().enumerate().collect::<VecDeque<_>>());
    let outcome = Mutex::new(Outcome::default());
    std::thread::scope(|scope| {
        for _ in 0..ex.jobs.max(1) {
            scope.spawn(|| loop {
                if ex.interrupt.load(Ordering::Relaxed) {
                    let left = queue.lock().map(|mut q| q.drain(..).count()).unwrap_or(0);
                    if let Ok(mut o) = outcome.lock() {
                        o.interrupted += left;
                    }
                    return;
                }
                let Some((k, run)) = queue.lock().ok().and_then(|mut q| q.pop_front()) else {
                    return;
                };
                let name = run
                    .dir
                    .file_name()
                    .unwrap_or_default()
                    .to_string_lossy()
                    .into_owned();
                let verb = if state::is_resumable(run) {
                    "resumed from its restart file"
                } else {
                    "started"
                };
                println!(
                    "[{}/{total}] {name}: {verb} ({})",
                    k + 1,
                    describe(&run.set)
                );
                let start = Instant::now();
                let state = run_one(ex, run);
                let secs = start.elapsed().as_secs_f64();
                let mut o = match outcome.lock() {
                    Ok(o) => o,
                    Err(p) => p.into_inner(),
                };
                match &state {
                    RunState::Completed(_) => o.completed += 1,
                    RunState::Interrupted => o.interrupted += 1,
                    _ => o.failed += 1,
                }
                println!(
                    "[{}/{total}] {name}: {} after {secs:.1} s",
                    k + 1,
                    state.status()
                );
                after_each();
                drop(o);
            });
        }
    });
    outcome.into_inner().unwrap_or_else(|p| p.into_inner())
}

/// Runs one set in a child process and records how it ended in the run folder.
fn run_one(ex: &Executor, run: &PlannedRun) -> RunState {
    match spawn_and_wait(ex, run) {
        Ok(record) => {
            let _ = write_record(&run.dir, &record);
            match read_state(run) {
                // the record is the sweep's word when the summary says nothing else
                RunState::Unfinished if record.status == "completed" => RunState::Failed(
                    "the run exited successfully but wrote no complete summary.json".into(),
                ),
                other => other,
            }
        }
        Err(e) => {
            let record = RunRecord {
                status: "failed".into(),
                error: Some(format!("{e:#}")),
                exit_code: None,
                wall_seconds: None,
            };
            let _ = write_record(&run.dir, &record);
            RunState::Failed(format!("{e:#}"))
        }
    }
}

fn write_record(dir: &Path, r: &RunRecord) -> anyhow::Result<()> {
    write_atomic(&dir.join(RECORD), &serde_json::to_vec_pretty(r)?)
}

fn spawn_and_wait(ex: &Executor, run: &PlannedRun) -> anyhow::Result<RunRecord> {
    let dir = &run.dir;
    // before anything in the folder is touched: a killed run with its restart and run
    // state is continued, not started again
    let resume = state::is_resumable(run);
    std::fs::create_dir_all(dir)
        .map_err(|e| anyhow::anyhow!("{}: cannot create the run folder: {e}", dir.display()))?;
    for stale in [SUMMARY, RECORD] {
        let _ = std::fs::remove_file(dir.join(stale));
    }
    write_atomic(
        &dir.join(SCENARIO),
        &serde_json::to_vec_pretty(&run.scenario)?,
    )?;
    let mut args: Vec<String> = vec![
        "run".into(),
        ex.base.display().to_string(),
        "--out".into(),
        dir.display().to_string(),
        "--quiet".into(),
        "--threads".into(),
        ex.threads.to_string(),
    ];
    for o in &run.overrides {
        args.push("--set".into());
        args.push(o.clone());
    }
    if resume {
        args.push("--resume".into());
    }
    let command = std::iter::once(ex.exe.display().to_string())
        .chain(args.iter().cloned())
        .map(|a| shell_quote(&a))
        .collect::<Vec<_>>()
        .join(" ");
    write_atomic(&dir.join("command.txt"), format!("{command}\n").as_bytes())?;
    write_record(
        dir,
        &RunRecord {
            status: "running".into(),
            error: None,
            exit_code: None,
            wall_seconds: None,
        },
    )?;
    let log = |name: &str| {
        std::fs::File::create(dir.join(name))
            .map_err(|e| anyhow::anyhow!("{}: cannot create {name}: {e}", dir.display()))
    };
    let start = Instant::now();
    let mut child = Command::new(&ex.exe)
        .args(&args)
        .stdin(Stdio::null())
        .stdout(log("stdout.log")?)
        .stderr(log("stderr.log")?)
        .spawn()
        .map_err(|e| anyhow::anyhow!("cannot start {}: {e}", ex.exe.display()))?;
    let mut forwarded = false;
    let status = loop {
        if let Some(s) = child.try_wait()? {
            break s;
        }
        if !forwarded && ex.interrupt.load(Ordering::Relaxed) {
            forward_interrupt(child.id());
            forwarded = true;
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let code = status.code();
    let summary_status = std::fs::read(dir.join(SUMMARY))
        .ok()
        .and_then(|b| serde_json::from_slice::<serde_json::Value>(&b).ok())
        .and_then(|v| v.get("status").and_then(|s| s.as_str()).map(str::to_string));
    let (status, error) = match (code, summary_status.as_deref()) {
        (Some(0), Some("completed")) => ("completed", None),
        (_, Some("interrupted")) | (Some(130), _) => ("interrupted", None),
        (_, Some(s)) if s.starts_with("failed") => {
            ("failed", Some(s.trim_start_matches("failed: ").to_string()))
        }
        _ => (
            "failed",
            Some(format!(
                "exit {}: {}",
                code.map_or("by signal".to_string(), |c| c.to_string()),
                stderr_tail(&dir.join("stderr.log"))
            )),
        ),
    };
    Ok(RunRecord {
        status: status.into(),
        error,
        exit_code: code,
        wall_seconds: Some(start.elapsed().as_secs_f64()),
    })
}

/// Sends SIGINT to a child so it writes its restart file and summary (Unix; elsewhere
/// the console's Ctrl-C reaches the child directly).
fn forward_interrupt(pid: u32) {
    #[cfg(unix)]
    {
        let _ = Command::new("kill")
            .arg("-INT")
            .arg(pid.to_string())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status();
    }
    #[cfg(not(unix))]
    let _ = pid;
}

/// The lines of a run's stderr that say what went wrong (`error:` lines, else the last
/// three lines), joined on one line.
fn stderr_tail(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let lines: Vec<&str> = text
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect();
    let errors: Vec<&str> = lines
        .iter()
        .copied()
        .filter(|l| l.starts_with("error"))
        .collect();
    let picked = if errors.is_empty() {
        lines[lines.len().saturating_sub(3)..].to_vec()
    } else {
        errors
    };
    let mut s = picked.join(" | ");
    if s.is_empty() {
        s = "no error message (see stderr.log)".into();
    }
    if s.chars().count() > 400 {
        s = s.chars().take(400).collect::<String>() + "…";
    }
    s
}

/// Quotes an argument for a POSIX shell when it needs it.
fn shell_quote(a: &str) -> String {
    if !a.is_empty()
        && a.chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./=:,+".contains(c))
    {
        a.to_string()
    } else {
        format!("'{}'", a.replace('\'', "'\\''"))
    }
}

/// Whether a run is skipped on resume (its summary is complete and its scenario current).
pub fn is_done(run: &PlannedRun) -> bool {
    state::read_state(run).is_done()
}
