//! Reading a restart file with errors that name the file, the field and the fix: a
//! `null` (a NaN or infinity that serde_json wrote) is traced to its field, e.g.
//! `particles[3] (id 17).x[2]`.

use crate::scenario::ScenarioError;
use powdersim_systems::restart::RestartFile;
use serde_json::Value;
use std::path::Path;

/// Reads and checks a restart file; errors name the file, the field and the fix.
pub fn read_restart(path: &Path) -> Result<RestartFile, ScenarioError> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        ScenarioError(format!(
            "{}: cannot read the restart file: {e} (run the fill first, or fix the path in particles: Restart(...))",
            path.display()
        ))
    })?;
    let file: RestartFile = serde_json::from_str(&text).map_err(|e| {
        let null = serde_json::from_str::<Value>(&text)
            .ok()
            .and_then(|v| first_null(&v));
        match null {
            Some(field) => ScenarioError(format!(
                "{}: {field} is null, i.e. NaN or infinite (JSON has no NaN): the state was written after the \
                 run went non-finite; restart from restart.before_failure.json or an earlier file",
                path.display()
            )),
            None => ScenarioError(format!(
                "{}:{}:{}: not a valid restart file: {e} (it must be written by powdersim run)",
                path.display(),
                e.line(),
                e.column()
            )),
        }
    })?;
    if let Some(p) = file.problem() {
        return Err(ScenarioError(format!("{}: {p}", path.display())));
    }
    Ok(file)
}

/// The path of the first `null` in a restart file's JSON (depth first, keys in sorted order),
/// with the particle's id beside a `particles[i]` element, or None.
pub fn first_null(v: &Value) -> Option<String> {
    fn walk(v: &Value, path: &mut String) -> bool {
        match v {
            Value::Null => true,
            Value::Array(items) => items.iter().enumerate().any(|(i, x)| {
                let len = path.len();
                path.push_str(&format!("[{i}]"));
                if path.starts_with("particles[") && !path[10..].contains('[') {
                    if let Some(id) = x.get("id").and_then(Value::as_u64) {
                        path.push_str(&format!(" (id {id})"));
                    }
                }
                let found = walk(x, path);
                if !found {
                    path.truncate(len);
                }
                found
            }),
            Value::Object(map) => map.iter().any(|(k, x)| {
                let len = path.len();
                if !path.is_empty() {
                    path.push('.');
                }
                path.push_str(k);
                let found = walk(x, path);
                if !found {
                    path.truncate(len);
                }
                found
            }),
            _ => false,
        }
    }
    let mut path = String::new();
    walk(v, &mut path).then_some(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_null_is_traced_to_its_field_and_particle() {
        let v: Value = serde_json::from_str(
            r#"{"time":{"t":0},"particles":[{"id":4,"x":[0,0,0]},{"id":9,"x":[0,1,null]}]}"#,
        )
        .unwrap();
        assert_eq!(first_null(&v).as_deref(), Some("particles[1] (id 9).x[2]"));
        let v: Value = serde_json::from_str(r#"{"time":{"t":null},"particles":[]}"#).unwrap();
        assert_eq!(first_null(&v).as_deref(), Some("time.t"));
        let v: Value = serde_json::from_str(r#"{"pairs":[{"a":1,"spring":[0,0,0]}]}"#).unwrap();
        assert_eq!(first_null(&v), None);
    }
}
