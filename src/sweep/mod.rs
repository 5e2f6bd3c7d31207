//! `powdersim sweep SWEEP.ron`: a grid or a list of parameter sets over a base scenario,
//! run one after another or N at a time, resumable, sharded for array jobs, and
//! tabulated in DIR/sweep.csv and DIR/sweep.md.
//!
//! - [`spec`]: the sweep file format;
//! - [`plan`]: parameter sets, run folder names, shards, checks against the base;
//! - [`state`]: each run's state on disk (the skip rule);
//! - [`table`]: the tables;
//! - [`runner`]: the child processes.

pub mod plan;
pub mod runner;
pub mod spec;
pub mod state;
pub mod table;

pub use plan::{expand, ParamSet, PlannedRun, Shard};
pub use spec::{load, LoadedSweep, Sweep, SweepMode};

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// Bad sweep input; the message names the file, the field and the fix.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct SweepError(pub String);

/// Options of `powdersim sweep`.
#[derive(Clone, Debug)]
pub struct SweepOptions {
    /// The sweep file.
    pub file: PathBuf,
    /// Runs at a time (overrides the file's `jobs`).
    pub jobs: Option<usize>,
    /// Run only this shard's sets.
    pub shard: Option<Shard>,
    /// Only rebuild the tables from the runs' folders.
    pub collect: bool,
    /// Rayon threads per run (default: the machine's cores / runs at a time, at least 1).
    pub threads: Option<usize>,
    /// Output folder (overrides the file's `out`).
    pub out: Option<PathBuf>,
    /// Extra `path=value` overrides for every run, after the file's `set`.
    pub sets: Vec<String>,
    /// Start at most this many runs, then stop as if interrupted (for a batch job's time
    /// limit: the next invocation resumes).
    pub max_runs: Option<usize>,
    /// The binary that runs each set.
    pub exe: PathBuf,
    /// Set by Ctrl-C.
    pub interrupt: Arc<AtomicBool>,
}

/// What `powdersim sweep` did, for the CLI's last lines and its exit code.
#[derive(Clone, Debug)]
pub struct SweepReport {
    /// Parameter sets in the sweep.
    pub sets: usize,
    /// Sets this invocation was responsible for (its shard).
    pub selected: usize,
    /// What happened to them.
    pub outcome: runner::Outcome,
    /// The tables.
    pub csv: PathBuf,
    /// The markdown table.
    pub markdown: PathBuf,
    /// Completed rows in the table (all shards).
    pub table_completed: usize,
}

/// Runs (or with `collect`, only tabulates) a sweep.
pub fn run(opts: &SweepOptions) -> anyhow::Result<SweepReport> {
    let loaded = spec::load(&opts.file)?;
    if opts.jobs == Some(0) {
        return Err(SweepError("--jobs 0: give 1 or more runs at a time".into()).into());
    }
    if opts.threads == Some(0) {
        return Err(SweepError("--threads 0: give 1 or more threads per run".into()).into());
    }
    let out = opts
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(&loaded.sweep.out));
    let runs = plan::plan(&loaded, &out, &opts.sets)?;
    let s = &loaded.sweep;
    let base = loaded.base.display().to_string();
    let metrics = s.metrics_for(runs.first().map(|r| &r.scenario));
    let write_table = || {
        let t = table::build(&runs, &metrics);
        if let Err(e) = t.write(&out, &s.name, &s.description, &base) {
            eprintln!("warning: cannot write the sweep table: {e:#}");
        }
        t
    };
    let selected: Vec<&PlannedRun> = runs
        .iter()
        .filter(|r| opts.shard.is_none_or(|sh| sh.takes(r.set.index)))
        .collect();
    let mut outcome = runner::Outcome::default();
    if !opts.collect {
        let (done, mut todo): (Vec<&PlannedRun>, Vec<&PlannedRun>) =
            selected.iter().copied().partition(|r| runner::is_done(r));
        outcome.skipped = done.len();
        let jobs = opts.jobs.unwrap_or(s.jobs).max(1);
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        let threads = opts.threads.unwrap_or((cores / jobs).max(1));
        let shard = opts.shard.map(|sh| sh.describe()).unwrap_or_default();
        println!(
            "sweep {}: {} parameter sets{shard}; {} to run here ({} completed before, skipped), {jobs} at a time, {threads} thread(s) each",
            s.name,
            runs.len(),
            todo.len(),
            done.len()
        );
        write_table();
        let later = todo.split_off(opts.max_runs.unwrap_or(usize::MAX).min(todo.len()));
        if !later.is_empty() {
            println!(
                "--max-runs {}: {} set(s) left for the next invocation",
                todo.len(),
                later.len()
            );
        }
        let ex = runner::Executor {
            exe: opts.exe.clone(),
            base: loaded.base.clone(),
            jobs,
            threads,
            interrupt: opts.interrupt.clone(),
        };
        let ran = runner::execute(&ex, todo, &|| {
            write_table();
        });
        outcome.completed = ran.completed;
        outcome.failed = ran.failed;
        outcome.interrupted = ran.interrupted + later.len();
    }
    let t = write_table();
    Ok(SweepReport {
        sets: runs.len(),
        selected: selected.len(),
        outcome,
        csv: out.join("sweep.csv"),
        markdown: out.join("sweep.md"),
        table_completed: t.rows.iter().filter(|r| r.status == "completed").count(),
    })
}

/// The CLI's `sweep` command: runs, prints where the tables are, and returns the exit
/// code (0 all of this shard's sets completed, 1 some failed, 130 interrupted).
pub fn cli(opts: &SweepOptions) -> anyhow::Result<u8> {
    let interrupt = opts.interrupt.clone();
    let _ = ctrlc::set_handler(move || interrupt.store(true, std::sync::atomic::Ordering::Relaxed));
    let r = run(opts)?;
    let o = &r.outcome;
    if opts.collect {
        println!(
            "collected {} parameter sets: {} completed",
            r.sets, r.table_completed
        );
    } else {
        println!(
            "this invocation: {} sets, {} completed, {} skipped (completed before), {} failed, {} not run (interrupted); table: {} of {} completed",
            r.selected, o.completed, o.skipped, o.failed, o.interrupted, r.table_completed, r.sets
        );
    }
    println!("tables: {} and {}", r.markdown.display(), r.csv.display());
    Ok(if o.interrupted > 0 {
        println!("stopped with sets left: run the same command again to resume");
        130
    } else if o.failed > 0 {
        1
    } else {
        0
    })
}

#[cfg(test)]
mod tests;
