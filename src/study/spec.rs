//! The study file (RON): a base scenario, a ladder of named rungs (explicit overrides
//! and an optional generated dt ladder), the reference (a rung or analytic values),
//! the metrics, and the noise floor.

use super::StudyError;
use crate::sweep::spec::OrderedMap;
use serde::Deserialize;
use serde_json::Value;
use std::path::{Path, PathBuf};

/// A study file: `Study(base: ..., out: ..., rungs: [...], reference: ..., metrics: [...])`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Study {
    /// Title of the table (default: the file's stem).
    #[serde(default)]
    pub name: String,
    /// Free text under the title.
    #[serde(default)]
    pub description: String,
    /// The base scenario, relative to the study file.
    pub base: String,
    /// Output folder, relative to the current directory.
    pub out: String,
    /// Overrides for every rung (and the shared fill), before the rung's own.
    #[serde(default)]
    pub set: OrderedMap<Value>,
    /// One fill run whose settled (and split) bed the rungs marked `shared_fill` start from.
    #[serde(default)]
    pub shared_fill: Option<SharedFill>,
    /// A generated ladder dt = t_col/k for every k and integrator (its rungs come first).
    #[serde(default)]
    pub dt_ladder: Option<DtLadder>,
    /// Explicit rungs.
    #[serde(default)]
    pub rungs: Vec<Rung>,
    /// What the errors are measured against.
    pub reference: Reference,
    /// summary.json fields (dotted paths); the first is the main metric (plotted).
    pub metrics: Vec<String>,
    /// Where the run-to-run spread comes from, printed beside the errors.
    #[serde(default)]
    pub noise: Option<Noise>,
    /// Runs at a time (`--jobs` overrides it).
    #[serde(default = "one")]
    pub jobs: usize,
}

fn one() -> usize {
    1
}

/// The shared fill: the base scenario (with the study's `set`) plus these overrides,
/// run once into OUT/fill; its `fill.restart.json` becomes the rungs' particles.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SharedFill {
    /// Overrides of the fill run (e.g. a short `time.duration`: only the fill matters).
    #[serde(default)]
    pub set: OrderedMap<Value>,
}

/// A generated dt ladder.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DtLadder {
    /// dt = t_col / k for each k (rung names `gfx_k5`, `verlet_k100`, ...).
    pub k: Vec<f64>,
    /// Integrators, each run at every k: "Gfx", "Verlet".
    pub integrators: Vec<String>,
    /// Extra overrides for these rungs.
    #[serde(default)]
    pub set: OrderedMap<Value>,
    /// Start these rungs from the shared fill.
    #[serde(default)]
    pub shared_fill: bool,
}

/// One rung of the ladder.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rung {
    /// Unique name (the table's first column; the reference names one).
    pub name: String,
    /// Overrides (`--set` paths and JSON values).
    #[serde(default)]
    pub set: OrderedMap<Value>,
    /// Start from the shared fill.
    #[serde(default)]
    pub shared_fill: bool,
    /// Start from a fill made like the shared fill but with this seed (run once into
    /// OUT/fill_seedN and shared by the rungs that name the same seed): the noise floor
    /// of fills made the same way as the one the dt rungs share.
    #[serde(default)]
    pub fill_seed: Option<u64>,
    /// A noise-floor run (same settings, another seed): its values give the spread, it
    /// is left out of the Pareto front and the plot.
    #[serde(default)]
    pub noise: bool,
}

/// What the errors are measured against.
#[derive(Clone, Debug, Deserialize)]
pub enum Reference {
    /// A rung's results (e.g. the finest dt with Verlet).
    Rung(String),
    /// Analytic values per metric: a number, or a field of each rung's own summary.
    Analytic(OrderedMap<AnalyticValue>),
}

/// An analytic reference value.
#[derive(Clone, Debug, Deserialize)]
pub enum AnalyticValue {
    /// A number, in the metric's units.
    Value(f64),
    /// A summary.json field of the same run (e.g. "contact_time_analytic_s").
    Field(String),
}

/// The noise floor.
#[derive(Clone, Debug, Deserialize)]
pub enum Noise {
    /// The rungs marked `noise: true`.
    Rungs,
    /// A finished sweep folder (its runs/*/summary.json), relative to the current directory.
    Sweep(String),
    /// (mean, standard deviation) per metric.
    Values(OrderedMap<(f64, f64)>),
}

/// A rung ready to plan: its name, overrides, and tags.
#[derive(Clone, Debug, PartialEq)]
pub struct RungPlan {
    /// Name.
    pub name: String,
    /// Overrides, in order.
    pub set: Vec<(String, Value)>,
    /// Starts from the shared fill.
    pub shared_fill: bool,
    /// Starts from the shared fill's procedure with this seed.
    pub fill_seed: Option<u64>,
    /// A noise-floor run.
    pub noise: bool,
}

/// A study file read from disk.
#[derive(Clone, Debug)]
pub struct LoadedStudy {
    /// The content.
    pub study: Study,
    /// The study file.
    pub path: PathBuf,
    /// The base scenario (resolved against the study file's folder).
    pub base: PathBuf,
    /// The rungs in table order (generated dt ladder first).
    pub rungs: Vec<RungPlan>,
}

/// The rungs in order: the dt ladder (per integrator, per k), then the explicit ones.
pub fn rungs(s: &Study) -> Vec<RungPlan> {
    let mut out = Vec::new();
    if let Some(l) = &s.dt_ladder {
        for integ in &l.integrators {
            for k in &l.k {
                let mut set = vec![
                    (
                        "physics.integrator".to_string(),
                        Value::String(integ.clone()),
                    ),
                    (
                        "time.dt".to_string(),
                        serde_json::json!({ "CollisionFraction": k }),
                    ),
                ];
                set.extend(l.set.0.iter().cloned());
                out.push(RungPlan {
                    name: format!(
                        "{}_k{}",
                        integ.to_lowercase(),
                        crate::sweep::table::fmt_number(*k)
                    ),
                    set,
                    shared_fill: l.shared_fill,
                    fill_seed: None,
                    noise: false,
                });
            }
        }
    }
    out.extend(s.rungs.iter().map(|r| RungPlan {
        name: r.name.clone(),
        set: r.set.0.clone(),
        shared_fill: r.shared_fill,
        fill_seed: r.fill_seed,
        noise: r.noise,
    }));
    out
}

/// Reads, parses and checks a study file (not yet its override paths).
pub fn load(path: &Path) -> Result<LoadedStudy, StudyError> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        StudyError(format!(
            "{}: cannot read the study file: {e} (check the path)",
            path.display()
        ))
    })?;
    let mut study = ron::Options::default()
        .from_str::<Study>(&text)
        .map_err(|e| {
            StudyError(format!(
            "{}:{}:{}: {} (a study file starts with `Study(`; see scenarios/study_collision.ron)",
            path.display(),
            e.span.start.line,
            e.span.start.col,
            e.code
        ))
        })?;
    if study.name.is_empty() {
        study.name = path
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("study")
            .to_string();
    }
    let rungs = rungs(&study);
    check(&study, &rungs).map_err(|e| StudyError(format!("{}: {e}", path.display())))?;
    let base = crate::io::resolve_beside(path, &study.base);
    Ok(LoadedStudy {
        study,
        path: path.to_path_buf(),
        base,
        rungs,
    })
}

/// Problems that need no scenario: an empty ladder, duplicate or unknown rung names,
/// unknown integrators, metrics, references and noise settings.
pub fn check(s: &Study, rungs: &[RungPlan]) -> Result<(), String> {
    if s.base.is_empty() || s.out.is_empty() {
        return Err("base and out must name the base scenario and the output folder".into());
    }
    if s.jobs == 0 {
        return Err("jobs: 0 runs at a time is not allowed (use jobs: 1 or more)".into());
    }
    if rungs.is_empty() {
        return Err("the ladder is empty: give `rungs: [(name: \"...\", set: {...})]` or a `dt_ladder: Some((k: [5, 10], integrators: [\"Gfx\"]))`".into());
    }
    if let Some(l) = &s.dt_ladder {
        if l.k.is_empty() || l.integrators.is_empty() {
            return Err("dt_ladder: needs at least one k and one integrator (e.g. k: [5, 10, 20, 50, 100], integrators: [\"Gfx\", \"Verlet\"])".into());
        }
        if let Some(bad) = l.k.iter().find(|k| !(k.is_finite() && **k > 0.0)) {
            return Err(format!(
                "dt_ladder.k: {bad} is not a number > 0 (dt = t_col / k)"
            ));
        }
        if let Some(bad) = l
            .integrators
            .iter()
            .find(|i| !["Gfx", "Verlet"].contains(&i.as_str()))
        {
            return Err(format!(
                "dt_ladder.integrators: unknown integrator {bad:?} (use \"Gfx\" or \"Verlet\")"
            ));
        }
    }
    for (i, r) in rungs.iter().enumerate() {
        if r.name.is_empty() {
            return Err(format!("rung {i}: empty name (give each rung a name)"));
        }
        if rungs[..i].iter().any(|o| o.name == r.name) {
            return Err(format!(
                "rung {:?} is given twice (rung names must be unique)",
                r.name
            ));
        }
    }
    if s.metrics.is_empty() {
        return Err(
            "metrics: empty (name summary.json fields, e.g. [\"bfe_mJ\"]; the first is plotted)"
                .into(),
        );
    }
    match &s.reference {
        Reference::Rung(name) if !rungs.iter().any(|r| r.name == *name) => {
            let names: Vec<&str> = rungs.iter().map(|r| r.name.as_str()).collect();
            return Err(format!(
                "reference: Rung({name:?}): no rung has that name (rungs: {})",
                names.join(", ")
            ));
        }
        Reference::Rung(name) if rungs.iter().any(|r| r.name == *name && r.noise) => {
            return Err(format!(
                "reference: Rung({name:?}) is a noise rung (reference a regular rung)"
            ));
        }
        Reference::Analytic(m) => {
            if let Some((k, _)) = m.0.iter().find(|(k, _)| !s.metrics.contains(k)) {
                return Err(format!(
                    "reference: Analytic: {k:?} is not one of the metrics {:?}",
                    s.metrics
                ));
            }
            if !m.0.iter().any(|(k, _)| *k == s.metrics[0]) {
                return Err(format!(
                    "reference: Analytic: give a value for the main metric {:?}",
                    s.metrics[0]
                ));
            }
        }
        Reference::Rung(_) => {}
    }
    if rungs.iter().any(|r| r.shared_fill) && s.shared_fill.is_none() {
        return Err(
            "some rungs have shared_fill: true but there is no `shared_fill: Some((set: {...}))`"
                .into(),
        );
    }
    if let Some(r) = rungs.iter().find(|r| r.fill_seed.is_some()) {
        if r.shared_fill {
            return Err(format!(
                "rung {:?}: give either shared_fill: true or fill_seed: Some(N), not both",
                r.name
            ));
        }
        if s.shared_fill.is_none() {
            return Err(format!(
                "rung {:?}: fill_seed: Some(N) makes a fill like the shared fill, but there is no \
                 `shared_fill: Some((set: {{...}}))`",
                r.name
            ));
        }
    }
    match &s.noise {
        Some(Noise::Rungs) if rungs.iter().filter(|r| r.noise).count() < 2 => {
            Err("noise: Rungs needs at least two rungs with noise: true".into())
        }
        Some(Noise::Values(v)) => match v.0.iter().find(|(k, _)| !s.metrics.contains(k)) {
            Some((k, _)) => Err(format!(
                "noise: Values: {k:?} is not one of the metrics {:?}",
                s.metrics
            )),
            None => Ok(()),
        },
        _ => Ok(()),
    }
}
