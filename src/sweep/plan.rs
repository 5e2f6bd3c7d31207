//! Expanding a sweep into parameter sets: grid order, list mode, `*` wildcards, the run
//! folder names (index, readable tag, hash), shards, and each set's effective scenario.

use super::spec::{LoadedSweep, OrderedMap, SweepMode};
use super::SweepError;
use crate::scenario::{apply_overrides, Scenario};
use serde_json::Value;
use std::path::{Path, PathBuf};

/// One run of a sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamSet {
    /// Position in the sweep (0-based), the same in every shard.
    pub index: usize,
    /// The set's parameters as written (path, value), in the file's order.
    pub params: Vec<(String, Value)>,
}

impl ParamSet {
    /// The run's folder name: `NNN_tag_hash`, stable for the same index and parameters.
    pub fn folder_name(&self) -> String {
        let mut tag = String::new();
        for (path, value) in &self.params {
            if !tag.is_empty() {
                tag.push(',');
            }
            let last = path.rsplit('.').next().unwrap_or(path);
            tag.push_str(last);
            tag.push('=');
            tag.push_str(&value_text(value));
        }
        let mut tag: String = tag
            .chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || "._=,+-".contains(c) {
                    c
                } else {
                    '_'
                }
            })
            .take(48)
            .collect();
        if tag.is_empty() {
            tag.push_str("base");
        }
        format!("{:03}_{tag}_{:08x}", self.index, self.hash() as u32)
    }

    /// FNV-1a hash of the parameters (`path=json` lines): stable across platforms and
    /// versions, unlike std's hasher.
    pub fn hash(&self) -> u64 {
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for (path, value) in &self.params {
            for b in format!("{path}={value}\n").bytes() {
                h ^= b as u64;
                h = h.wrapping_mul(0x0000_0100_0000_01b3);
            }
        }
        h
    }
}

/// A value as a short text: strings unquoted, everything else as compact JSON.
pub fn value_text(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// The parameter sets of a mode, in order: a grid is a Cartesian product whose first
/// parameter varies slowest (the last fastest, like nested loops written in file order).
pub fn expand(mode: &SweepMode) -> Vec<ParamSet> {
    match mode {
        SweepMode::List(list) => list
            .iter()
            .enumerate()
            .map(|(index, m)| ParamSet {
                index,
                params: m.0.clone(),
            })
            .collect(),
        SweepMode::Grid(OrderedMap(axes)) => {
            let total: usize = axes.iter().map(|(_, v)| v.len()).product();
            (0..total)
                .map(|index| {
                    let mut rest = index;
                    let mut params = vec![(String::new(), Value::Null); axes.len()];
                    for (slot, (path, values)) in params.iter_mut().zip(axes).rev() {
                        *slot = (path.clone(), values[rest % values.len()].clone());
                        rest /= values.len();
                    }
                    ParamSet { index, params }
                })
                .collect()
        }
    }
}

/// Which sets a shard runs: `--shard I/N` takes the sets whose index ≡ I (mod N), I 0-based.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// This shard's number, 0 ≤ index < count.
    pub index: usize,
    /// How many shards share the sweep.
    pub count: usize,
}

impl Shard {
    /// Parses `I/N` (0 ≤ I < N), e.g. `--shard $SLURM_ARRAY_TASK_ID/4` with `--array=0-3`.
    pub fn parse(text: &str) -> Result<Shard, SweepError> {
        let fix = "give I/N with shards numbered from 0, e.g. --shard 0/4 … --shard 3/4 (Slurm: --array=0-3 and --shard $SLURM_ARRAY_TASK_ID/4)";
        let (i, n) = text
            .split_once('/')
            .ok_or_else(|| SweepError(format!("--shard {text:?}: expected I/N ({fix})")))?;
        let parse = |s: &str, what: &str| {
            s.trim().parse::<usize>().map_err(|_| {
                SweepError(format!(
                    "--shard {text:?}: the {what} {s:?} is not a whole number ≥ 0 ({fix})"
                ))
            })
        };
        let (index, count) = (parse(i, "shard index")?, parse(n, "shard count")?);
        if count == 0 {
            return Err(SweepError(format!(
                "--shard {text:?}: the shard count must be ≥ 1 ({fix})"
            )));
        }
        if index >= count {
            return Err(SweepError(format!(
                "--shard {text:?}: the shard index {index} must be below the count {count} (shards are 0..{}; {fix})",
                count - 1
            )));
        }
        Ok(Shard { index, count })
    }

    /// For a status line: ", shard I/N (index ≡ I mod N)".
    pub fn describe(&self) -> String {
        format!(
            ", shard {}/{} (index ≡ {} mod {})",
            self.index, self.count, self.index, self.count
        )
    }

    /// Whether this shard runs the set with this index.
    pub fn takes(&self, index: usize) -> bool {
        index % self.count == self.index
    }
}

/// A set ready to run: its folder, its `--set` overrides and its effective scenario.
#[derive(Clone, Debug)]
pub struct PlannedRun {
    /// The parameter set.
    pub set: ParamSet,
    /// The run's folder.
    pub dir: PathBuf,
    /// Every override in order (fixed sets first, then the set's own, `*` expanded), as
    /// `path=json` for `powdersim run --set`.
    pub overrides: Vec<String>,
    /// The base scenario after the overrides, as JSON (compared on resume).
    pub scenario: Value,
}

/// Expands the sweep and checks every set against the base scenario, so that a bad
/// parameter path or value is reported before anything runs. `extra` are `--set`
/// overrides from the command line, applied after the file's `set`.
pub fn plan(
    loaded: &LoadedSweep,
    out: &Path,
    extra: &[String],
) -> Result<Vec<PlannedRun>, SweepError> {
    let file = loaded.path.display();
    let base = crate::scenario::load(&loaded.base, &[]).map_err(|e| {
        SweepError(format!(
            "{file}: base: the base scenario does not load: {e} (fix `base`, a path relative to the sweep file)"
        ))
    })?;
    let tree = serde_json::to_value(&base.scenario)
        .map_err(|e| SweepError(format!("internal error serialising the base scenario: {e}")))?;
    let mut fixed = Vec::new();
    for (path, value) in &loaded.sweep.set.0 {
        let field = format!("set[{path:?}]");
        for p in expand_wildcards(&tree, path).map_err(|e| bad_path(loaded, &field, &e))? {
            let one = format!("{p}={value}");
            apply_overrides(&base.scenario, std::slice::from_ref(&one))
                .map_err(|e| bad_path(loaded, &field, &e))?;
            fixed.push(one);
        }
    }
    for (k, e) in extra.iter().enumerate() {
        apply_overrides(&base.scenario, std::slice::from_ref(e))
            .map_err(|err| SweepError(format!("command line --set #{}: {err}", k + 1)))?;
        fixed.push(e.clone());
    }
    let field_of = |set: &ParamSet, path: &str| match loaded.sweep.mode {
        SweepMode::Grid(_) => format!("mode.Grid[{path:?}]"),
        SweepMode::List(_) => format!("mode.List[{}][{path:?}]", set.index),
    };
    let mut runs = Vec::new();
    for set in expand(&loaded.sweep.mode) {
        let mut overrides = fixed.clone();
        for (path, value) in &set.params {
            let field = field_of(&set, path);
            for p in expand_wildcards(&tree, path).map_err(|e| bad_path(loaded, &field, &e))? {
                let one = format!("{p}={value}");
                apply_overrides(&base.scenario, std::slice::from_ref(&one))
                    .map_err(|e| bad_path(loaded, &field, &e))?;
                overrides.push(one);
            }
        }
        let scenario = apply_overrides(&base.scenario, &overrides)
            .map_err(|e| SweepError(format!("{file}: parameter set {}: {e}", set.index)))?;
        let problems = crate::scenario::validate(&scenario);
        if !problems.is_empty() {
            return Err(SweepError(format!(
                "{file}: parameter set {} ({}) makes an invalid scenario:\n  - {}\n(fix the values in `mode`)",
                set.index,
                describe(&set),
                problems.join("\n  - ")
            )));
        }
        let scenario = serde_json::to_value(&scenario)
            .map_err(|e| SweepError(format!("internal error serialising a scenario: {e}")))?;
        runs.push(PlannedRun {
            dir: out.join("runs").join(set.folder_name()),
            set,
            overrides,
            scenario,
        });
    }
    Ok(runs)
}

fn bad_path(loaded: &LoadedSweep, field: &str, err: &str) -> SweepError {
    SweepError(format!(
        "{}: {field}: {err} (a parameter is a dotted path into the base scenario {}, as for `powdersim run --set`; `*` matches every key, e.g. materials.*.mu)",
        loaded.path.display(),
        loaded.base.display()
    ))
}

/// `path=value, ...` of a set, for messages.
pub fn describe(set: &ParamSet) -> String {
    set.params
        .iter()
        .map(|(p, v)| format!("{p}={}", value_text(v)))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Expands `*` segments over the keys of the object they stand in (`materials.*.mu` →
/// one path per material); a path without `*` is returned as it is.
pub fn expand_wildcards(tree: &Value, path: &str) -> Result<Vec<String>, String> {
    if !path.split('.').any(|s| s == "*") {
        return Ok(vec![path.to_string()]);
    }
    let mut out = Vec::new();
    walk(
        tree,
        &path.split('.').collect::<Vec<_>>(),
        String::new(),
        &mut out,
    )?;
    Ok(out)
}

fn walk(node: &Value, segs: &[&str], prefix: String, out: &mut Vec<String>) -> Result<(), String> {
    let join = |seg: &str| {
        if prefix.is_empty() {
            seg.to_string()
        } else {
            format!("{prefix}.{seg}")
        }
    };
    let Some((seg, rest)) = segs.split_first() else {
        out.push(prefix);
        return Ok(());
    };
    if *seg == "*" {
        let Value::Object(m) = node else {
            return Err(format!(
                "`*` after `{prefix}` stands where there is no map of fields"
            ));
        };
        if m.is_empty() {
            return Err(format!("`*` after `{prefix}`: the map is empty"));
        }
        for (k, v) in m {
            walk(v, rest, join(k), out)?;
        }
        return Ok(());
    }
    let next = match node {
        Value::Object(m) if m.contains_key(*seg) => m.get(*seg),
        Value::Array(a) => seg.parse::<usize>().ok().and_then(|i| a.get(i)),
        // an externally tagged enum: step through its one variant, keep the segment
        Value::Object(m) if m.len() == 1 => {
            return walk(m.values().next().unwrap_or(&Value::Null), segs, prefix, out)
        }
        _ => None,
    };
    match next {
        Some(n) => walk(n, rest, join(seg), out),
        None => Err(format!(
            "no field `{seg}` under `{}`",
            if prefix.is_empty() {
                "the top level"
            } else {
                &prefix
            }
        )),
    }
}

/// The overridden scenario as JSON, for comparing a stored run with the current plan.
pub fn scenario_json(s: &Scenario) -> Option<Value> {
    serde_json::to_value(s).ok()
}
