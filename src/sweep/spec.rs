//! The sweep file (RON): a base scenario, an output folder, and a grid or a list of
//! parameter sets, each parameter a dotted `--set` path into the base scenario.

use super::SweepError;
use crate::testers::TesterSpec;
use serde::de::{Deserializer, MapAccess, Visitor};
use serde::Deserialize;
use serde_json::Value;
use std::fmt;
use std::marker::PhantomData;
use std::path::{Path, PathBuf};

/// The metrics tabulated when a sweep file names none and its base scenario has no
/// tester (summary.json fields every run writes); with a tester, its
/// [`headline_fields`](crate::testers::Tester::headline_fields). The table always adds
/// the run's whole wall time (`wall_s`, from the sweep's run record).
pub const SCENE_METRICS: [&str; 3] = ["particles_final", "max_overlap_ratio", "steps"];

/// A sweep file: `Sweep(base: ..., out: ..., mode: Grid({...}) | List([...]), ...)`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sweep {
    /// Sweep name (the table's title; default: the file's stem).
    #[serde(default)]
    pub name: String,
    /// Free text for the table's heading.
    #[serde(default)]
    pub description: String,
    /// The base scenario, relative to the sweep file.
    pub base: String,
    /// Output folder, relative to the current directory (like `run --out`).
    pub out: String,
    /// How the parameter sets are made.
    pub mode: SweepMode,
    /// Overrides applied to every run before the set's own parameters.
    #[serde(default)]
    pub set: OrderedMap<Value>,
    /// Runs at a time (separate processes; `--jobs` overrides it).
    #[serde(default = "one")]
    pub jobs: usize,
    /// summary.json fields to tabulate (dotted paths allowed, e.g. `fill.particles`);
    /// without it, the base scenario's tester's headline fields ([`Sweep::metrics_for`]).
    #[serde(default, deserialize_with = "some_list")]
    pub metrics: Option<Vec<String>>,
}

impl Sweep {
    /// The columns of the table: the file's `metrics`, else the headline fields of the
    /// tester in `scenario` (a planned run's scenario as JSON), else [`SCENE_METRICS`].
    pub fn metrics_for(&self, scenario: Option<&Value>) -> Vec<String> {
        if let Some(m) = &self.metrics {
            return m.clone();
        }
        let tester = scenario
            .and_then(|v| v.get("tester"))
            .and_then(|t| serde_json::from_value::<Option<TesterSpec>>(t.clone()).ok())
            .flatten();
        let fields = tester
            .as_ref()
            .map_or(&[][..], |t| t.tester().headline_fields());
        let fields = if fields.is_empty() {
            &SCENE_METRICS[..]
        } else {
            fields
        };
        fields.iter().map(|s| s.to_string()).collect()
    }
}

fn one() -> usize {
    1
}

/// `metrics: [...]` as written (a plain list, not RON's `Some([...])`).
fn some_list<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Vec<String>>, D::Error> {
    Vec::<String>::deserialize(d).map(Some)
}

/// How the parameter sets are made.
#[derive(Clone, Debug, Deserialize)]
pub enum SweepMode {
    /// Every combination of the listed values; the first parameter varies slowest.
    Grid(OrderedMap<Vec<Value>>),
    /// The parameter sets as written, one map per run.
    List(Vec<OrderedMap<Value>>),
}

/// A map that keeps the file's key order and rejects duplicate keys.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct OrderedMap<V>(pub Vec<(String, V)>);

impl<'de, V: Deserialize<'de>> Deserialize<'de> for OrderedMap<V> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V_<V>(PhantomData<V>);
        impl<'de, V: Deserialize<'de>> Visitor<'de> for V_<V> {
            type Value = OrderedMap<V>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a map from parameter paths (strings) to values")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut m: A) -> Result<Self::Value, A::Error> {
                let mut out: Vec<(String, V)> = Vec::new();
                while let Some((k, v)) = m.next_entry::<String, V>()? {
                    if out.iter().any(|(o, _)| *o == k) {
                        return Err(serde::de::Error::custom(format!(
                            "the key {k:?} is given twice (keep one)"
                        )));
                    }
                    out.push((k, v));
                }
                Ok(OrderedMap(out))
            }
        }
        d.deserialize_map(V_(PhantomData))
    }
}

/// A sweep file read from disk, with the paths it names resolved.
#[derive(Clone, Debug)]
pub struct LoadedSweep {
    /// The file's content.
    pub sweep: Sweep,
    /// The sweep file.
    pub path: PathBuf,
    /// The base scenario file (resolved against the sweep file's folder).
    pub base: PathBuf,
}

/// Reads and parses a sweep file and checks its shape (not yet the parameter paths).
pub fn load(path: &Path) -> Result<LoadedSweep, SweepError> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        SweepError(format!(
            "{}: cannot read the sweep file: {e} (check the path)",
            path.display()
        ))
    })?;
    let mut sweep = parse(&text, path)?;
    if sweep.name.is_empty() {
        sweep.name = path
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("sweep")
            .trim_end_matches(".sweep")
            .to_string();
    }
    check_shape(&sweep).map_err(|e| SweepError(format!("{}: {e}", path.display())))?;
    let base = crate::io::resolve_beside(path, &sweep.base);
    Ok(LoadedSweep {
        sweep,
        path: path.to_path_buf(),
        base,
    })
}

/// Parses sweep RON text; errors carry the file, line and column.
pub fn parse(text: &str, path: &Path) -> Result<Sweep, SweepError> {
    ron::Options::default()
        .from_str::<Sweep>(text)
        .map_err(|e| {
            let hint = match &e.code {
                ron::Error::ExpectedDifferentStructName { found, .. } if *found == "Scenario" => {
                    " (this is a scenario: run it with `powdersim run`; a sweep file starts with `Sweep(`)"
                }
                _ => " (see the README's \"Sweeps\" section for the format)",
            };
            SweepError(format!(
                "{}:{}:{}: {}{hint}",
                path.display(),
                e.span.start.line,
                e.span.start.col,
                e.code
            ))
        })
}

/// Problems that need no base scenario: empty grids and lists, `jobs: 0`.
fn check_shape(s: &Sweep) -> Result<(), String> {
    if s.jobs == 0 {
        return Err("jobs: 0 runs at a time is not allowed (use jobs: 1 or more)".into());
    }
    if s.base.is_empty() {
        return Err("base: empty (name the base scenario file, relative to the sweep file)".into());
    }
    if s.out.is_empty() {
        return Err("out: empty (name the output folder, e.g. out: \"out/my_sweep\")".into());
    }
    if s.metrics.as_ref().is_some_and(|m| m.is_empty()) {
        return Err(
            "metrics: empty list (name summary.json fields, e.g. [\"bfe_mJ\"], or leave the field out for the tester's own)"
                .into(),
        );
    }
    match &s.mode {
        SweepMode::Grid(g) if g.0.is_empty() => {
            Err("mode: Grid({}) has no parameters (add e.g. \"materials.powder.mu\": [0.3, 0.75])".into())
        }
        SweepMode::Grid(g) => match g.0.iter().find(|(_, v)| v.is_empty()) {
            Some((k, _)) => Err(format!(
                "mode.Grid[{k:?}]: empty list of values (give at least one value or remove the parameter)"
            )),
            None => Ok(()),
        },
        SweepMode::List(l) if l.is_empty() => Err(
            "mode: List([]) has no parameter sets (add e.g. {\"materials.powder.mu\": 0.3})".into(),
        ),
        SweepMode::List(_) => Ok(()),
    }
}
