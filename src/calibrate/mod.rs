//! `powdersim calibrate CAL.ron`: find the particle parameters that reproduce measured
//! tester results (issue 17). A calibration names the parameters to fit (any `--set`
//! path with a range, optionally on a log scale), the targets (a measured value with its
//! uncertainty, and the scenario and summary field that produce it) and a budget.
//!
//! Each evaluation is one point in parameter space, run as one `powdersim run` child per
//! target scenario through the sweep runner (so it resumes after an interruption, skips
//! what completed, and shards with `--shard I/N` like a sweep); its misfit is the mean
//! over the targets of ((simulated − measured) / σ)², σ² = uncertainty² + noise² (the
//! target's seed-to-seed noise floor, where given).
//!
//! The search ([`surrogate`]): an optimised Latin hypercube of `budget.initial` points
//! ([`design`]), then rounds of `budget.batch` points, each the maximum of the misfit's
//! expected improvement under one Gaussian process per target (egobox-gp; the noise
//! taken from the targets' noise floors), until `budget.total`; then the surrogate's
//! verdict ([`identify`]: best point, acceptable region, sensitivities, identifiability)
//! and `budget.checks` points of the acceptable region re-run to check it. Every point
//! is written to OUT/points.csv before it runs ([`points`]), so an interrupted or
//! sharded calibration reads back the same points. With `--shard I/N` an invocation runs
//! its share of the current round and stops there; the next round is proposed by the
//! first invocation that finds the round complete (the proposal depends only on the
//! results, so any shard proposes the same).

pub mod design;
pub mod identify;
pub mod maps;
pub mod noise;
pub mod points;
pub mod report;
pub mod spec;
pub mod surrogate;

use crate::sweep::plan::{plan, PlannedRun};
use crate::sweep::runner::{execute, is_done, Executor, Outcome};
use crate::sweep::spec::{LoadedSweep, OrderedMap, Sweep, SweepMode};
use crate::sweep::Shard;
use serde_json::Value;
use spec::{LoadedCalibration, Target};
use std::collections::HashSet;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// Options of `powdersim calibrate`.
#[derive(Clone, Debug)]
pub struct CalibrateOptions {
    /// The calibration file.
    pub file: PathBuf,
    /// Runs at a time (overrides the file's `jobs`).
    pub jobs: Option<usize>,
    /// Rayon threads per run (default: the cores / runs at a time).
    pub threads: Option<usize>,
    /// Output folder (overrides the file's `out`).
    pub out: Option<PathBuf>,
    /// Run only this shard's evaluations.
    pub shard: Option<Shard>,
    /// Only tabulate what the runs' folders hold.
    pub collect: bool,
    /// The binary that runs each evaluation.
    pub exe: PathBuf,
    /// Set by Ctrl-C.
    pub interrupt: Arc<AtomicBool>,
}

/// The targets that one scenario (with one set of overrides) produces: one run each per
/// evaluation.
pub struct TargetGroup {
    /// Indices into the calibration's targets.
    pub targets: Vec<usize>,
    /// The runs, one per evaluation in order.
    pub runs: Vec<PlannedRun>,
}

/// The initial design's points, as parameter values.
pub fn design_points(c: &spec::Calibration) -> Vec<points::Point> {
    design::latin_hypercube(c.budget.initial, c.parameters.len(), c.seed)
        .into_iter()
        .map(|u| points::Point {
            round: 0,
            stage: points::Stage::Design,
            params: values_at(c, &u),
        })
        .collect()
}

/// The parameter values at `u` in the unit cube.
pub fn values_at(c: &spec::Calibration, u: &[f64]) -> Vec<f64> {
    c.parameters
        .iter()
        .zip(u)
        .map(|(p, &u)| p.value(u))
        .collect()
}

/// A point's place in the unit cube.
pub fn unit_of(c: &spec::Calibration, params: &[f64]) -> Vec<f64> {
    c.parameters
        .iter()
        .zip(params)
        .map(|(p, &v)| p.unit(v))
        .collect()
}

/// Each target's noise floor (0 where not given).
pub fn noise_of(c: &spec::Calibration) -> Vec<f64> {
    c.targets.iter().map(|t| t.noise.unwrap_or(0.0)).collect()
}

/// The completed evaluations (every target in) among `rows`, as surrogate data; with
/// `without_checks`, the check points are left out.
pub fn data_of(
    c: &spec::Calibration,
    rows: &[report::Evaluation],
    without_checks: bool,
) -> surrogate::Data {
    let mut data = surrogate::Data::default();
    for r in rows {
        if without_checks && r.stage == points::Stage::Check {
            continue;
        }
        if let Some(y) = r.simulated.iter().copied().collect::<Option<Vec<f64>>>() {
            data.x.push(unit_of(c, &r.params));
            data.y.push(y);
        }
    }
    data
}

/// Fits the surrogate to `data`.
pub fn fit_surrogate(
    c: &spec::Calibration,
    data: &surrogate::Data,
) -> anyhow::Result<surrogate::Surrogate> {
    let measured: Vec<f64> = c.targets.iter().map(|t| t.value).collect();
    let sigma: Vec<f64> = c.targets.iter().map(|t| t.sigma()).collect();
    surrogate::Surrogate::fit(data, &measured, &sigma, &noise_of(c), None)
}

/// The runs of every target group for `points` under `out` (checked against the
/// scenarios, so that a bad path or value fails before anything runs).
pub fn plan_groups(
    loaded: &LoadedCalibration,
    out: &std::path::Path,
    points: &[points::Point],
) -> anyhow::Result<Vec<TargetGroup>> {
    let c = &loaded.calibration;
    let list: Vec<OrderedMap<Value>> = points
        .iter()
        .map(|x| {
            OrderedMap(
                c.parameters
                    .iter()
                    .zip(&x.params)
                    .map(|(p, &v)| (p.set.clone(), Value::from(v)))
                    .collect(),
            )
        })
        .collect();
    plan_list(loaded, &out.join("evaluations"), list)
}

/// The runs of every target group for a list of `--set` maps, under `dir/G_STEM/`.
pub fn plan_list(
    loaded: &LoadedCalibration,
    dir: &std::path::Path,
    list: Vec<OrderedMap<Value>>,
) -> anyhow::Result<Vec<TargetGroup>> {
    let c = &loaded.calibration;
    let mut groups: Vec<(String, Vec<usize>)> = Vec::new();
    for (i, t) in c.targets.iter().enumerate() {
        let key = group_key(t);
        match groups.iter_mut().find(|g| g.0 == key) {
            Some(g) => g.1.push(i),
            None => groups.push((key, vec![i])),
        }
    }
    let mut out_groups = Vec::new();
    for (g, (_, targets)) in groups.into_iter().enumerate() {
        let t = &c.targets[targets[0]];
        let base = loaded.scenario_path(t);
        let stem = base
            .file_stem()
            .map_or("scenario".into(), |s| s.to_string_lossy().into_owned());
        let sweep = LoadedSweep {
            sweep: Sweep {
                name: format!("{} {stem}", c.name),
                description: String::new(),
                base: t.scenario.clone(),
                out: String::new(),
                mode: SweepMode::List(list.clone()),
                set: t.set.clone(),
                jobs: c.jobs,
                metrics: None,
            },
            path: loaded.path.clone(),
            base,
        };
        let runs = plan(&sweep, &dir.join(format!("{g}_{stem}")), &[])
            .map_err(|e| anyhow::anyhow!("targets[{}] ({}): {e}", targets[0], t.name))?;
        out_groups.push(TargetGroup { targets, runs });
    }
    Ok(out_groups)
}

fn group_key(t: &Target) -> String {
    format!(
        "{}|{}",
        t.scenario,
        serde_json::to_string(&t.set.0).unwrap_or_default()
    )
}

/// What `powdersim calibrate` did.
#[derive(Clone, Debug)]
pub struct CalibrateReport {
    /// Evaluation points chosen so far.
    pub evaluations: usize,
    /// Runs done by this invocation and before it.
    pub outcome: Outcome,
    /// Why the invocation stopped where it did.
    pub stopped: String,
    /// The tables and report.
    pub report: report::Written,
}

/// Runs (or with `collect`, only tabulates) a calibration.
pub fn run(opts: &CalibrateOptions) -> anyhow::Result<CalibrateReport> {
    let mut loaded = spec::load(&opts.file)?;
    anyhow::ensure!(
        opts.jobs != Some(0),
        "--jobs 0: give 1 or more runs at a time"
    );
    anyhow::ensure!(
        opts.threads != Some(0),
        "--threads 0: give 1 or more threads per run"
    );
    let out = opts
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(&loaded.calibration.out));
    let jobs = opts.jobs.unwrap_or(loaded.calibration.jobs).max(1);
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let exec = Execution {
        opts,
        jobs,
        threads: opts.threads.unwrap_or((cores / jobs).max(1)),
    };
    let mut outcome = Outcome::default();
    // runs this invocation has counted or attempted: a failed one is not retried every round
    let mut seen: HashSet<PathBuf> = HashSet::new();
    if !loaded.calibration.noise_seeds.is_empty() {
        let groups = noise::plan(&loaded, &out)?;
        if !opts.collect {
            let elsewhere = run_groups(&groups, &loaded, &exec, &mut seen, &mut outcome);
            if let Some(stopped) = stop_reason(&outcome, elsewhere) {
                return Ok(CalibrateReport {
                    evaluations: 0,
                    outcome,
                    stopped,
                    report: report::Written::nothing(&out),
                });
            }
        }
        noise::apply(&mut loaded, &groups, &out)?;
        for t in loaded
            .calibration
            .targets
            .iter()
            .filter(|t| t.noise_measured)
        {
            println!(
                "calibration: noise floor of {}: {} (sd over seeds {:?})",
                t.name,
                t.noise.unwrap_or(0.0),
                loaded.calibration.noise_seeds
            );
        }
    }
    let c = &loaded.calibration;
    let mut pts = match points::read(c, &out)? {
        Some(p) => p,
        None => {
            let p = design_points(c);
            if !opts.collect {
                points::write(c, &out, &p)?;
            }
            p
        }
    };
    let stopped = loop {
        let groups = plan_groups(&loaded, &out, &pts)?;
        if opts.collect {
            break "collected (no runs)".to_string();
        }
        let elsewhere = run_groups(&groups, &loaded, &exec, &mut seen, &mut outcome);
        if let Some(reason) = stop_reason(&outcome, elsewhere) {
            break reason;
        }
        check_fields(&loaded, &groups)?;
        let rows = report::rows(c, &pts, &groups);
        let searched = pts
            .iter()
            .filter(|p| p.stage != points::Stage::Check)
            .count();
        let round = pts.last().map_or(0, |p| p.round) + 1;
        if searched < c.budget.total {
            let data = data_of(c, &rows, false);
            anyhow::ensure!(
                data.x.len() >= 2,
                "{}: only {} of {} evaluations completed, too few for the surrogate: see the failed runs' run.log under {}",
                opts.file.display(),
                data.x.len(),
                rows.len(),
                out.join("evaluations").display()
            );
            let s = fit_surrogate(c, &data)?;
            let n = c.budget.batch.min(c.budget.total - searched);
            let picks = surrogate::propose(
                &s,
                &data,
                &noise_of(c),
                n,
                c.seed.wrapping_mul(1_000_003).wrapping_add(round as u64),
            )?;
            for u in picks {
                pts.push(points::Point {
                    round,
                    stage: points::Stage::Search,
                    params: values_at(c, &u),
                });
            }
            points::write(c, &out, &pts)?;
            println!(
                "calibration: round {round}: {n} point{} picked by expected improvement",
                if n == 1 { "" } else { "s" }
            );
            continue;
        }
        if c.budget.checks > 0 && !pts.iter().any(|p| p.stage == points::Stage::Check) {
            let data = data_of(c, &rows, false);
            let s = fit_surrogate(c, &data)?;
            let a = identify::analyse(&s, c.parameters.len(), c.acceptance, &names(c))?;
            for u in identify::check_points(&a, c.budget.checks) {
                pts.push(points::Point {
                    round,
                    stage: points::Stage::Check,
                    params: values_at(c, &u),
                });
            }
            points::write(c, &out, &pts)?;
            println!("calibration: round {round}: re-running points of the acceptable region to check the surrogate");
            continue;
        }
        break "complete".to_string();
    };
    let groups = plan_groups(&loaded, &out, &pts)?;
    let rows = report::rows(c, &pts, &groups);
    let written = report::write(c, &rows, &out)?;
    Ok(CalibrateReport {
        evaluations: pts.len(),
        outcome,
        stopped,
        report: written,
    })
}

/// How an invocation runs its children.
struct Execution<'a> {
    opts: &'a CalibrateOptions,
    jobs: usize,
    threads: usize,
}

/// Runs this invocation's share of `groups` (skipping what completed before and what it
/// already tried); returns how many runs of other shards are still pending.
fn run_groups(
    groups: &[TargetGroup],
    loaded: &LoadedCalibration,
    exec: &Execution,
    seen: &mut HashSet<PathBuf>,
    outcome: &mut Outcome,
) -> usize {
    let opts = exec.opts;
    let mut elsewhere = 0;
    for g in groups {
        let (selected, others): (Vec<&PlannedRun>, Vec<&PlannedRun>) = g
            .runs
            .iter()
            .partition(|r| opts.shard.is_none_or(|sh| sh.takes(r.set.index)));
        elsewhere += others.iter().filter(|r| !is_done(r)).count();
        let (done, todo): (Vec<&PlannedRun>, Vec<&PlannedRun>) =
            selected.into_iter().partition(|r| is_done(r));
        outcome.skipped += done.iter().filter(|r| seen.insert(r.dir.clone())).count();
        let todo: Vec<&PlannedRun> = todo
            .into_iter()
            .filter(|r| seen.insert(r.dir.clone()))
            .collect();
        let ex = Executor {
            exe: opts.exe.clone(),
            base: loaded.scenario_path(&loaded.calibration.targets[g.targets[0]]),
            jobs: exec.jobs,
            threads: exec.threads,
            interrupt: opts.interrupt.clone(),
        };
        let ran = execute(&ex, todo, &|| {});
        outcome.completed += ran.completed;
        outcome.failed += ran.failed;
        outcome.interrupted += ran.interrupted;
    }
    elsewhere
}

/// Why an invocation stops after running its share, if it does.
fn stop_reason(outcome: &Outcome, elsewhere: usize) -> Option<String> {
    if outcome.interrupted > 0 {
        return Some("interrupted: run the same command again to continue".to_string());
    }
    (elsewhere > 0).then(|| {
        format!("this shard's runs are done; {elsewhere} runs of other shards are pending: run every shard, then any of them again for the next round")
    })
}

/// Fails, naming the target and the fields there are, when a completed run's
/// summary.json has no such field at all (a field that is null is a failed measurement
/// of that run, not a bad name).
pub fn check_fields(loaded: &LoadedCalibration, groups: &[TargetGroup]) -> anyhow::Result<()> {
    let c = &loaded.calibration;
    for g in groups {
        let Some(summary) = g.runs.iter().find_map(|r| {
            std::fs::read(r.dir.join("summary.json"))
                .ok()
                .and_then(|b| serde_json::from_slice::<Value>(&b).ok())
        }) else {
            continue;
        };
        for &t in &g.targets {
            let field = &c.targets[t].field;
            if field
                .split('.')
                .try_fold(&summary, |node, seg| node.get(seg))
                .is_none()
            {
                let fields: Vec<String> = summary
                    .as_object()
                    .map(|m| {
                        m.iter()
                            .filter(|(_, v)| v.is_number() || v.is_object())
                            .map(|(k, _)| k.clone())
                            .collect()
                    })
                    .unwrap_or_default();
                anyhow::bail!(
                    "{}: targets[{t}] ({}): field {field:?} is not in the summary.json of {} (numeric fields there: {}; dotted paths reach into objects)",
                    loaded.path.display(),
                    c.targets[t].name,
                    c.targets[t].scenario,
                    fields.join(", ")
                );
            }
        }
    }
    Ok(())
}

/// The parameters' paths.
pub fn names(c: &spec::Calibration) -> Vec<String> {
    c.parameters.iter().map(|p| p.set.clone()).collect()
}

/// The CLI's `calibrate`: runs, prints the best point and where the report is, and
/// returns the exit code (0 every selected run completed, 1 some failed, 130
/// interrupted).
pub fn cli(opts: &CalibrateOptions) -> anyhow::Result<u8> {
    let interrupt = opts.interrupt.clone();
    let _ = ctrlc::set_handler(move || interrupt.store(true, std::sync::atomic::Ordering::Relaxed));
    let r = run(opts)?;
    let o = &r.outcome;
    println!(
        "calibration: {} evaluations; runs this invocation: {} completed, {} skipped (completed before), {} failed, {} interrupted; {}",
        r.evaluations, o.completed, o.skipped, o.failed, o.interrupted, r.stopped
    );
    println!("{}", r.report.best_line);
    for l in &r.report.verdict_lines {
        println!("{l}");
    }
    println!(
        "report: {}, table: {}",
        r.report.markdown.display(),
        r.report.csv.display()
    );
    Ok(if o.interrupted > 0 {
        130
    } else if o.failed > 0 {
        1
    } else {
        0
    })
}
