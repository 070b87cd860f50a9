//! TOML reading, once for every file kind (system, env, path, scenario): read, parse, deserialize with
//! unknown keys refused, and every error naming the file and the key path.

use std::path::Path;

use serde::de::DeserializeOwned;
use serde_path_to_error::Segment;

use crate::error::{ConfigError, Problem};

/// A dotted-key override, e.g. (`sediment.phi_deg`, 4.0).
pub type Override = (String, toml::Value);

/// The text of `path`; `what` names the kind of file in the error ("system", "path", ...).
pub fn read_text(path: &Path, what: &str) -> Result<String, ConfigError> {
    std::fs::read_to_string(path).map_err(|e| {
        ConfigError::single(path.display().to_string(), "(file)", "", format!("cannot read the {what} file: {e}"))
    })
}

/// `text` as a TOML table; `source_name` names it in the error.
pub fn parse_table(text: &str, source_name: &str) -> Result<toml::Table, ConfigError> {
    text.parse::<toml::Table>().map_err(|e| {
        // The parser's own text draws the line with a caret over several lines; one line says the same.
        let at = e.span().and_then(|span| text.get(..span.start)).map(|before| {
            let line = before.matches('\n').count() + 1;
            let column = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
            format!(" at line {line}, column {column}")
        });
        ConfigError::single(
            source_name,
            "(file)",
            "",
            format!("is not valid TOML{}: {}", at.unwrap_or_default(), e.message().trim()),
        )
    })
}

/// The TOML table in `path`.
pub fn read_table(path: &Path, what: &str) -> Result<toml::Table, ConfigError> {
    parse_table(&read_text(path, what)?, &path.display().to_string())
}

/// `value` deserialized into `T` (whose structs deny unknown fields), the error naming the key path.
pub fn deserialize<'de, T, D>(value: D, source_name: &str) -> Result<T, ConfigError>
where
    T: serde::Deserialize<'de>,
    D: serde::Deserializer<'de>,
    D::Error: std::fmt::Display,
{
    serde_path_to_error::deserialize(value).map_err(|e| serde_problem(source_name, &e))
}

/// `value` deserialized into `T` with every unknown key and every value of the wrong type found, not only
/// serde's first: an unknown key is recorded and taken out, a wrong value recorded and replaced by one of the
/// type serde expected (or taken out), and the rest deserialized again. The `T` is `None` when a value was of
/// the wrong type (a placeholder is no value to check ranges on) or a required key is missing.
pub fn deserialize_collecting<T: DeserializeOwned>(
    mut value: toml::Value,
    source_name: &str,
) -> (Option<T>, Vec<Problem>) {
    let mut problems: Vec<Problem> = Vec::new();
    let mut mistyped = false;
    loop {
        let e = match serde_path_to_error::deserialize::<_, T>(value.clone()) {
            Ok(t) => return (if mistyped { None } else { Some(t) }, problems),
            Err(e) => e,
        };
        let problem = serde_problem(source_name, &e).problems.swap_remove(0);
        let segments: Vec<Segment> = e.path().iter().cloned().collect();
        let unknown_key = problem.allowed.starts_with("unknown field");
        let replacement = if unknown_key { None } else { placeholder(&problem.allowed) };
        let stop = problem.allowed.starts_with("missing field") || (!unknown_key && replacement.is_none());
        problems.push(problem);
        // At most one problem a key: a placeholder serde refuses again is taken out instead.
        let again = problems.len() > 1 && problems[problems.len() - 2].key == problems[problems.len() - 1].key;
        if again {
            problems.pop();
        }
        mistyped |= !unknown_key;
        let fixed = match replacement {
            Some(v) if !again => put_at(&mut value, &segments, Some(v)),
            _ => put_at(&mut value, &segments, None),
        };
        if (stop && !again) || !fixed {
            return (None, problems);
        }
    }
}

/// A value of the type a serde message expects ("invalid type: string \"soft\", expected f64"), or the first
/// of the variants it lists, to stand in for a wrong one so that deserialisation goes on to the other keys.
fn placeholder(message: &str) -> Option<toml::Value> {
    if let Some(variants) = message.split_once("expected one of `").map(|(_, rest)| rest) {
        return variants.split('`').next().map(|v| toml::Value::String(v.to_string()));
    }
    let expected = message.rsplit_once("expected ")?.1.trim();
    Some(match expected {
        "f64" | "f32" => toml::Value::Float(0.0),
        "u8" | "u16" | "u32" | "u64" | "usize" | "i8" | "i16" | "i32" | "i64" | "isize" => toml::Value::Integer(0),
        "a boolean" => toml::Value::Boolean(false),
        "a string" => toml::Value::String(String::new()),
        "a sequence" => toml::Value::Array(Vec::new()),
        e if e.starts_with("struct ") || e == "a map" => toml::Value::Table(toml::Table::new()),
        _ => return None,
    })
}

/// Puts `new` at `path` in `value`, or takes out what is there (`None`); false when the path does not lead
/// to a key or an element.
fn put_at(value: &mut toml::Value, path: &[Segment], new: Option<toml::Value>) -> bool {
    let Some((last, parents)) = path.split_last() else { return false };
    let mut at = value;
    for segment in parents {
        at = match (segment, at) {
            (Segment::Map { key }, toml::Value::Table(t)) => match t.get_mut(key) {
                Some(v) => v,
                None => return false,
            },
            (Segment::Seq { index }, toml::Value::Array(a)) => match a.get_mut(*index) {
                Some(v) => v,
                None => return false,
            },
            _ => return false,
        };
    }
    match (last, at, new) {
        (Segment::Map { key }, toml::Value::Table(t), Some(v)) => t.insert(key.clone(), v).is_some(),
        (Segment::Map { key }, toml::Value::Table(t), None) => t.remove(key).is_some(),
        (Segment::Seq { index }, toml::Value::Array(a), Some(v)) if *index < a.len() => {
            a[*index] = v;
            true
        }
        _ => false,
    }
}

/// The TOML file `path` as a `T`.
pub fn read_typed<T: DeserializeOwned>(path: &Path, what: &str) -> Result<T, ConfigError> {
    deserialize(toml::Value::Table(read_table(path, what)?), &path.display().to_string())
}

/// A deserialization error as one problem: the key path (`(file)` for the whole table) and the first line
/// of serde's message (the TOML deserializer appends "in `section`", which the key path already says).
pub fn serde_problem<E: std::fmt::Display>(source_name: &str, e: &serde_path_to_error::Error<E>) -> ConfigError {
    let message = e.inner().to_string();
    let first_line = message.lines().next().unwrap_or("").trim().to_string();
    let path = e.path().to_string();
    let key = if path == "." { "(file)".to_string() } else { path };
    ConfigError::single(source_name, key, "", first_line)
}

/// A table of overrides as (dotted key, value), nested tables flattened to dotted paths.
pub fn flatten_dotted(table: &toml::Table) -> Vec<Override> {
    fn walk(prefix: &str, table: &toml::Table, out: &mut Vec<Override>) {
        for (k, v) in table {
            let key = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
            match v {
                toml::Value::Table(t) => walk(&key, t, out),
                other => out.push((key, other.clone())),
            }
        }
    }
    let mut out = Vec::new();
    walk("", table, &mut out);
    out
}

/// The `overrides` argument: a table of dotted system keys (or nested tables) to values, as it crosses
/// from Python; checked against the system's schema when applied.
pub fn overrides_from_table(table: Option<&crate::io::env::LooseTable>) -> Result<Vec<Override>, ConfigError> {
    let Some(table) = table else { return Ok(Vec::new()) };
    let given = serde_json::Value::Object(table.clone());
    let table: toml::Table = serde_json::from_value(given.clone()).map_err(|e| {
        ConfigError::single(
            "<overrides>",
            "overrides",
            given.to_string(),
            format!("must be a table of dotted keys to values: {e}"),
        )
    })?;
    Ok(flatten_dotted(&table))
}

/// Sets `dotted_key` in `table`. The key must already exist (every schema key is required in a system
/// file, so this is the schema), and an integer may stand for a float.
pub fn apply_override(table: &mut toml::Table, dotted_key: &str, value: toml::Value) -> Result<(), String> {
    let parts: Vec<&str> = dotted_key.split('.').collect();
    let (last, parents) = parts.split_last().ok_or_else(|| "an empty key is not a system key".to_string())?;
    let mut current = table;
    for (depth, part) in parents.iter().enumerate() {
        current = match current.get_mut(*part) {
            Some(toml::Value::Table(t)) => t,
            _ => {
                return Err(format!(
                    "no such key in the system configuration (`{}` is not a section)",
                    parts[..=depth].join(".")
                ))
            }
        };
    }
    if !current.contains_key(*last) {
        let mut known: Vec<&str> = current.keys().map(String::as_str).collect();
        known.sort();
        return Err(format!("no such key in the system configuration; keys here are: {}", known.join(", ")));
    }
    let slot = current.get_mut(*last).expect("checked above");
    if let toml::Value::Table(_) = slot {
        return Err("is a section, not a value; override its keys one by one".to_string());
    }
    *slot = match (&*slot, value) {
        (toml::Value::Float(_), toml::Value::Integer(i)) => toml::Value::Float(i as f64),
        (_, v) => v,
    };
    Ok(())
}
