//! `--set key=value` overrides on a JSON config: the one engine behind every
//! command's `--set` (bristle configs, scenarios, optimisation configs).
//!
//! A key is a dotted path (`root.y.prescribed_mm.constant`, `bristles.0.length_mm`);
//! every part must exist, so a typo is caught and the message lists the fields that
//! do exist. The value is parsed as JSON (`1e-6`, `true`, `[1, 2]`, `{"a": 1}`) and
//! taken as a string when it is not JSON (`--set side=upper`).

use serde_json::Value;
use thiserror::Error;

/// An override that could not be applied; the message names the key and the fix.
#[derive(Debug, Error, Clone, PartialEq)]
#[error("--set {key}: {reason}")]
pub struct OverrideError {
    /// The key as given (or the whole assignment when it has no `=`).
    pub key: String,
    /// What is wrong.
    pub reason: String,
}

/// Split `key=value` at the first `=`, trimming both sides.
pub fn parse_assignment(assignment: &str) -> Result<(&str, &str), OverrideError> {
    match assignment.split_once('=') {
        Some((k, v)) if !k.trim().is_empty() => Ok((k.trim(), v.trim())),
        _ => Err(OverrideError {
            key: assignment.to_string(),
            reason: "expected key=value, e.g. --set simulation.rtol=1e-6".into(),
        }),
    }
}

/// A raw `--set` value: JSON if it parses as JSON, else a string.
pub fn parse_value(raw: &str) -> Value {
    serde_json::from_str(raw).unwrap_or_else(|_| Value::String(raw.to_string()))
}

/// Set the dotted path `key` in `root` to `value`. Every part of the path must exist,
/// except that the last part may be new in an object whose path is listed in
/// `open_objects` (a settings section whose fields are all optional).
pub fn set_path(
    root: &mut Value,
    key: &str,
    value: Value,
    open_objects: &[&str],
) -> Result<(), OverrideError> {
    let err = |reason: String| OverrideError {
        key: key.to_string(),
        reason,
    };
    let parts: Vec<&str> = key.split('.').collect();
    let mut cur = root;
    for (i, p) in parts.iter().enumerate() {
        let last = i + 1 == parts.len();
        let parent_path = parts[..i].join(".");
        cur = match cur {
            Value::Object(o) => {
                if !o.contains_key(*p) {
                    if last && open_objects.contains(&parent_path.as_str()) {
                        o.insert((*p).to_string(), value);
                        return Ok(());
                    }
                    let keys: Vec<&str> = o.keys().map(|k| k.as_str()).collect();
                    return Err(err(format!(
                        "no field `{p}` here (fields: {})",
                        keys.join(", ")
                    )));
                }
                o.get_mut(*p).expect("key checked above")
            }
            Value::Array(a) => {
                let idx: usize = p
                    .parse()
                    .map_err(|_| err(format!("`{p}` must be an index into a list")))?;
                let len = a.len();
                a.get_mut(idx)
                    .ok_or_else(|| err(format!("index {idx} out of range (length {len})")))?
            }
            _ => return Err(err(format!("`{p}` is inside a plain value"))),
        };
        if last {
            *cur = value;
            return Ok(());
        }
    }
    Ok(())
}

/// Apply `key=value` assignments in order (see [`set_path`]).
pub fn apply_all(
    root: &mut Value,
    assignments: &[String],
    open_objects: &[&str],
) -> Result<(), OverrideError> {
    for a in assignments {
        let (k, raw) = parse_assignment(a)?;
        set_path(root, k, parse_value(raw), open_objects)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn sets_nested_fields_and_list_items() {
        let mut v = json!({"a": {"b": 1.0}, "l": [{"x": 1}, {"x": 2}]});
        apply_all(&mut v, &["a.b=2.5".into(), "l.1.x=\"s\"".into()], &[]).unwrap();
        assert_eq!(v, json!({"a": {"b": 2.5}, "l": [{"x": 1}, {"x": "s"}]}));
    }

    #[test]
    fn unknown_fields_and_bad_indices_are_named() {
        let mut v = json!({"a": {"b": 1.0}, "l": [1]});
        let e = set_path(&mut v, "a.c", json!(1), &[]).unwrap_err();
        assert!(e.to_string().contains("no field `c`") && e.to_string().contains("b"));
        let e = set_path(&mut v, "l.3", json!(1), &[]).unwrap_err();
        assert!(e.to_string().contains("out of range (length 1)"));
        assert!(parse_assignment("nokey").is_err());
        // an open section takes new leaves
        set_path(&mut v, "a.c", json!(3), &["a"]).unwrap();
        assert_eq!(v["a"]["c"], json!(3));
    }
}
