//! `powdersim study STUDY.ron`: a scenario along a ladder of settings (dt, integrator,
//! neighbour rebuild rule, particle size, ...), each rung a `powdersim run` child process
//! through the sweep machinery (resumable, N at a time), then a table of wall time,
//! particle-steps/s, the metrics, their error against a reference, and the largest
//! overlap (DIR/study.md, DIR/study.csv) and a plot of wall time against error with the
//! Pareto front (DIR/study.png).
//!
//! - [`spec`]: the study file;
//! - [`report`]: rows, errors, noise floor, Pareto front;
//! - [`halving`]: the convergence rule on pairs of rungs at dt and dt/2;
//! - [`table`]: study.md and study.csv;
//! - [`plot`]: the figure;
//! - [`shard`]: `--shard I/N` and the shared fill's lock.

pub mod halving;
pub mod plot;
pub mod report;
pub mod shard;
pub mod spec;
pub mod table;

use crate::sweep::plan::{PlannedRun, Shard};
use crate::sweep::runner;
use crate::sweep::spec::{LoadedSweep, OrderedMap, Sweep, SweepMode};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// Bad study input; the message names the file, the field and the fix.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct StudyError(pub String);

/// Options of `powdersim study`.
#[derive(Clone, Debug)]
pub struct StudyOptions {
    /// The study file.
    pub file: PathBuf,
    /// Runs at a time (overrides the file's `jobs`).
    pub jobs: Option<usize>,
    /// Rayon threads per run (default: cores / jobs).
    pub threads: Option<usize>,
    /// Output folder (overrides the file's `out`).
    pub out: Option<PathBuf>,
    /// Only rebuild the tables and the plot from the runs' folders.
    pub collect: bool,
    /// Run only this shard's rungs (index ≡ I mod N); the shared fill is run by the
    /// first invocation that needs it, the others wait for it.
    pub shard: Option<Shard>,
    /// The binary that runs each rung.
    pub exe: PathBuf,
    /// Set by Ctrl-C.
    pub interrupt: Arc<AtomicBool>,
}

/// What a study invocation did.
#[derive(Clone, Debug)]
pub struct StudyReport {
    /// Rungs in the study.
    pub rungs: usize,
    /// What happened to the rungs run now.
    pub outcome: runner::Outcome,
    /// The table.
    pub table: report::StudyTable,
    /// DIR/study.md, DIR/study.csv, DIR/study.png.
    pub files: [PathBuf; 3],
}

/// A sweep over the base scenario with these parameter sets (the study's `set` first).
fn as_sweep(
    loaded: &spec::LoadedStudy,
    sets: Vec<OrderedMap<Value>>,
    extra: &OrderedMap<Value>,
) -> LoadedSweep {
    let s = &loaded.study;
    let mut set = s.set.clone();
    set.0.extend(extra.0.iter().cloned());
    LoadedSweep {
        sweep: Sweep {
            name: s.name.clone(),
            description: s.description.clone(),
            base: s.base.clone(),
            out: s.out.clone(),
            mode: SweepMode::List(sets),
            set,
            jobs: s.jobs,
            metrics: Some(s.metrics.clone()),
        },
        path: loaded.path.clone(),
        base: loaded.base.clone(),
    }
}

/// The fills a study's rungs start from: the shared fill (key None) and the seeded fills
/// (key Some(seed)), each its restart file.
pub type Fills = std::collections::BTreeMap<Option<u64>, PathBuf>;

/// The fills the rungs need (None: the shared fill; Some(seed): a seeded one); with a
/// shard, only those its own rungs start from (a shard running one rung on the shared
/// fill does not pour the seeded fills of the others' rungs first).
fn needed_fills(loaded: &spec::LoadedStudy, shard: Option<Shard>) -> Vec<Option<u64>> {
    let mut keys: Vec<Option<u64>> = loaded
        .rungs
        .iter()
        .enumerate()
        .filter(|(i, _)| shard.is_none_or(|s| s.takes(*i)))
        .filter_map(|(_, r)| {
            if r.shared_fill {
                Some(None)
            } else {
                r.fill_seed.map(Some)
            }
        })
        .collect();
    keys.sort();
    keys.dedup();
    keys
}

/// The folder of a fill: OUT/fill, or OUT/fill_seedN.
fn fill_dir(out: &Path, seed: Option<u64>) -> PathBuf {
    out.join(seed.map_or("fill".to_string(), |s| format!("fill_seed{s}")))
}

/// Plans every rung (checking its overrides against the base); rungs on a fill start
/// from its restart file in `fills` when they are given.
fn plan_rungs(
    loaded: &spec::LoadedStudy,
    out: &Path,
    fills: Option<&Fills>,
) -> anyhow::Result<Vec<PlannedRun>> {
    let sets = loaded
        .rungs
        .iter()
        .map(|r| OrderedMap(r.set.clone()))
        .collect();
    let mut runs =
        crate::sweep::plan::plan(&as_sweep(loaded, sets, &OrderedMap::default()), out, &[])?;
    if let Some(fills) = fills {
        let base = crate::scenario::load(&loaded.base, &[])?;
        for (run, rung) in runs.iter_mut().zip(&loaded.rungs) {
            let key = if rung.shared_fill {
                Some(None)
            } else {
                rung.fill_seed.map(Some)
            };
            if let Some(restart) = key.and_then(|k| fills.get(&k)) {
                run.overrides.push(format!(
                    "particles={}",
                    serde_json::json!({ "Restart": restart.display().to_string() })
                ));
                let s = crate::scenario::apply_overrides(&base.scenario, &run.overrides).map_err(
                    |e| {
                        StudyError(format!(
                            "{}: rung {:?}: {e}",
                            loaded.path.display(),
                            rung.name
                        ))
                    },
                )?;
                run.scenario = serde_json::to_value(&s)?;
            }
        }
    }
    Ok(runs)
}

/// Runs a fill once (skipped when done) and returns its restart file: the shared fill
/// (`seed` None) or one made the same way with another seed.
fn shared_fill(
    loaded: &spec::LoadedStudy,
    out: &Path,
    ex: &runner::Executor,
    seed: Option<u64>,
) -> anyhow::Result<PathBuf> {
    let mut fill = loaded.study.shared_fill.clone().unwrap_or_default();
    if let Some(s) = seed {
        fill.set.0.push(("seed".to_string(), Value::from(s)));
    }
    let sweep = as_sweep(loaded, vec![OrderedMap::default()], &fill.set);
    let mut runs = crate::sweep::plan::plan(&sweep, out, &[])?;
    let mut run = runs.remove(0);
    run.dir = fill_dir(out, seed);
    let mut run_fill = || -> anyhow::Result<()> {
        println!(
            "study {}: the fill {} (into {})",
            loaded.study.name,
            seed.map_or("shared by the rungs".to_string(), |s| format!(
                "with seed {s}"
            )),
            run.dir.display()
        );
        let o = runner::execute(ex, vec![&run], &|| {});
        if o.completed != 1 {
            return Err(StudyError(format!(
                "the shared fill did not complete (see {}/stderr.log and run.json; fix it and run the study again)",
                run.dir.display()
            ))
            .into());
        }
        Ok(())
    };
    shard::with_fill_lock(
        out,
        &run.dir.file_name().unwrap_or_default().to_string_lossy(),
        &|| runner::is_done(&run),
        &mut run_fill,
        &ex.interrupt,
        std::time::Duration::from_secs(2),
    )?;
    let restart = std::path::absolute(run.dir.join("fill.restart.json"))?;
    if !restart.exists() {
        return Err(StudyError(format!(
            "{}: the shared fill wrote no fill.restart.json (its base scenario must fill: particles: Fill(...))",
            run.dir.display()
        ))
        .into());
    }
    Ok(restart)
}

/// Loads a study file and checks every rung's overrides against the base scenario
/// without running anything; returns the number of rungs.
pub fn check(file: &Path) -> anyhow::Result<usize> {
    let loaded = spec::load(file)?;
    report::NoiseSource::from_spec(&loaded.study)?;
    Ok(plan_rungs(&loaded, Path::new(&loaded.study.out), None)?.len())
}

/// Runs (or with `collect`, only tabulates) a study.
pub fn run(opts: &StudyOptions) -> anyhow::Result<StudyReport> {
    let loaded = spec::load(&opts.file)?;
    if opts.jobs == Some(0) || opts.threads == Some(0) {
        return Err(StudyError("--jobs and --threads must be 1 or more".into()).into());
    }
    let out = opts
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(&loaded.study.out));
    // every rung's overrides are checked before anything runs
    let mut runs = plan_rungs(&loaded, &out, None)?;
    let noise = report::NoiseSource::from_spec(&loaded.study)?;
    let jobs = opts.jobs.unwrap_or(loaded.study.jobs).max(1);
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let ex = runner::Executor {
        exe: opts.exe.clone(),
        base: loaded.base.clone(),
        jobs,
        threads: opts.threads.unwrap_or((cores / jobs).max(1)),
        interrupt: opts.interrupt.clone(),
    };
    let mut outcome = runner::Outcome::default();
    // collecting reads every rung's fill; running, only this shard's
    let needed = needed_fills(&loaded, opts.shard.filter(|_| !opts.collect));
    if !needed.is_empty() {
        let mut fills = Fills::new();
        for seed in needed {
            let restart = if opts.collect {
                std::path::absolute(fill_dir(&out, seed).join("fill.restart.json"))?
            } else {
                shared_fill(&loaded, &out, &ex, seed)?
            };
            fills.insert(seed, restart);
        }
        runs = plan_rungs(&loaded, &out, Some(&fills))?;
    }
    let tabulate = || -> anyhow::Result<report::StudyTable> {
        let t = report::build(&loaded, &runs, &noise);
        table::write(&t, &loaded, &out)?;
        Ok(t)
    };
    if !opts.collect {
        let (done, todo): (Vec<&PlannedRun>, Vec<&PlannedRun>) = runs
            .iter()
            .filter(|r| opts.shard.is_none_or(|s| s.takes(r.set.index)))
            .partition(|r| runner::is_done(r));
        outcome.skipped = done.len();
        let shard = opts.shard.map(|s| s.describe()).unwrap_or_default();
        println!(
            "study {}: {} rungs{shard}; {} to run here ({} completed before), {jobs} at a time, {} thread(s) each",
            loaded.study.name,
            runs.len(),
            todo.len(),
            done.len(),
            ex.threads
        );
        let ran = runner::execute(&ex, todo, &|| {
            if let Err(e) = tabulate() {
                eprintln!("warning: cannot write the study table: {e:#}");
            }
        });
        outcome.completed = ran.completed;
        outcome.failed = ran.failed;
        outcome.interrupted = ran.interrupted;
    }
    let table = tabulate()?;
    Ok(StudyReport {
        rungs: runs.len(),
        outcome,
        table,
        files: ["study.md", "study.csv", "study.png"].map(|f| out.join(f)),
    })
}

/// The CLI's `study` command: runs, prints the table's place, returns the exit code (0
/// all rungs completed, 1 some failed, 130 interrupted).
pub fn cli(opts: &StudyOptions) -> anyhow::Result<u8> {
    let interrupt = opts.interrupt.clone();
    let _ = ctrlc::set_handler(move || interrupt.store(true, std::sync::atomic::Ordering::Relaxed));
    let r = run(opts)?;
    let o = &r.outcome;
    println!(
        "{} rungs: {} completed now, {} skipped (completed before), {} failed, {} interrupted",
        r.rungs, o.completed, o.skipped, o.failed, o.interrupted
    );
    print!("{}", r.table.noise_lines().join(""));
    println!(
        "tables and plot: {}, {}, {}",
        r.files[0].display(),
        r.files[1].display(),
        r.files[2].display()
    );
    Ok(if o.interrupted > 0 {
        130
    } else if o.failed > 0 {
        1
    } else {
        0
    })
}
