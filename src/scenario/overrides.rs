//! `--set path=value` overrides: the scenario is turned into a JSON tree, the value put at
//! the dotted path, and the tree read back (so every field can be overridden and the
//! result is type-checked like the file).

use super::schema::Scenario;
use serde_json::Value;

/// Applies `path=value` overrides in order. A path segment that names no field steps
/// through an enum variant transparently (`particles.count` reaches
/// `particles.Fill.count`); a value is read as JSON (`0.05`, `true`, `[0,0,-9.81]`,
/// `{"Fixed":1e-6}`), else taken as a string.
pub fn apply_overrides(s: &Scenario, sets: &[String]) -> Result<Scenario, String> {
    let mut tree = serde_json::to_value(s)
        .map_err(|e| format!("internal error serialising the scenario: {e}"))?;
    for set in sets {
        let (path, value) = set.split_once('=').ok_or_else(|| {
            format!("--set {set:?}: expected path=value, e.g. --set materials.powder.mu=0.05")
        })?;
        let value: Value =
            serde_json::from_str(value).unwrap_or_else(|_| Value::String(value.to_string()));
        let slot = find(&mut tree, path).map_err(|e| format!("--set {set}: {e}"))?;
        *slot = value;
    }
    serde_json::from_value(tree).map_err(|e| {
        format!(
            "--set {}: the result is not a valid scenario: {e}",
            sets.join(" --set ")
        )
    })
}

fn find<'a>(tree: &'a mut Value, path: &str) -> Result<&'a mut Value, String> {
    // Walk read-only first to explain a bad path, then mutably.
    let mut node: &Value = tree;
    let mut walked = String::new();
    for seg in path.split('.') {
        match step_ref(node, seg) {
            Some(next) => node = next,
            None => {
                let here = if walked.is_empty() {
                    "the top level".to_string()
                } else {
                    format!("`{walked}`")
                };
                return Err(format!(
                    "no field `{seg}` under {here} (it has: {})",
                    keys(node)
                ));
            }
        }
        if !walked.is_empty() {
            walked.push('.');
        }
        walked.push_str(seg);
    }
    let mut node = tree;
    for seg in path.split('.') {
        node = step(node, seg).ok_or_else(|| format!("cannot reach `{path}`"))?;
    }
    Ok(node)
}

fn step_ref<'a>(node: &'a Value, seg: &str) -> Option<&'a Value> {
    match node {
        Value::Object(m) if m.contains_key(seg) => m.get(seg),
        Value::Array(a) => a.get(seg.parse::<usize>().ok()?),
        Value::Object(m) if m.len() == 1 => step_ref(m.values().next()?, seg),
        _ => None,
    }
}

fn keys(v: &Value) -> String {
    match v {
        Value::Object(m) => m.keys().cloned().collect::<Vec<_>>().join(", "),
        Value::Array(a) => format!("indices 0..{}", a.len()),
        _ => "no fields".into(),
    }
}

fn step<'a>(node: &'a mut Value, seg: &str) -> Option<&'a mut Value> {
    let has = match &*node {
        Value::Object(m) => m.contains_key(seg),
        Value::Array(a) => seg.parse::<usize>().is_ok_and(|i| i < a.len()),
        _ => false,
    };
    if has {
        return match node {
            Value::Object(m) => m.get_mut(seg),
            Value::Array(a) => a.get_mut(seg.parse::<usize>().ok()?),
            _ => None,
        };
    }
    // step through a single-variant object (an externally tagged enum) or an Option
    if let Value::Object(m) = node {
        if m.len() == 1 {
            let inner = m.values_mut().next()?;
            return step(inner, seg);
        }
    }
    None
}
