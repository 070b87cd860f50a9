//! The system configuration from TOML: file -> table -> overrides applied by dotted path -> typed
//! structs (unknown keys refused, the key path kept on every error) -> range checks, so an override is
//! checked exactly like a value written in the file.

use std::path::Path;

use crate::config::SystemConfig;
use crate::error::{ConfigError, Problem};
use crate::io::toml::{apply_override, deserialize_collecting, parse_table, read_table, Override};

impl SystemConfig {
    /// Parses and checks a system file with no overrides.
    pub fn from_file(path: &Path) -> Result<SystemConfig, ConfigError> {
        load_system(path, &[], "")
    }

    /// Parses and checks TOML text; `source_name` names it in errors.
    pub fn from_toml_str(text: &str, source_name: &str) -> Result<SystemConfig, ConfigError> {
        match from_table(parse_table(text, source_name)?, &[], source_name, "")? {
            (Some(config), problems) if problems.is_empty() => Ok(config),
            (_, problems) => Err(ConfigError { source_name: source_name.to_string(), problems }),
        }
    }
}

/// Loads `path`, applies `overrides` and checks the result. `overrides_source` names where the overrides
/// came from (a scenario file), so an error in one points there.
pub fn load_system(path: &Path, overrides: &[Override], overrides_source: &str) -> Result<SystemConfig, ConfigError> {
    let source_name = path.display().to_string();
    match load_system_with_problems(path, overrides, overrides_source)? {
        (Some(config), problems) if problems.is_empty() => Ok(config),
        (_, problems) => Err(ConfigError { source_name, problems }),
    }
}

/// [`load_system`]'s system and every problem in it (unknown keys and types, then ranges and cross-field
/// rules), for a caller that goes on checking what depends on it (a scenario's commands against its drives)
/// before it reports; the system is `None` when it could not be built. A problem an override set says so.
pub fn load_system_with_problems(
    path: &Path,
    overrides: &[Override],
    overrides_source: &str,
) -> Result<(Option<SystemConfig>, Vec<Problem>), ConfigError> {
    from_table(read_table(path, "system")?, overrides, &path.display().to_string(), overrides_source)
}

fn from_table(
    mut table: toml::Table,
    overrides: &[Override],
    source_name: &str,
    overrides_source: &str,
) -> Result<(Option<SystemConfig>, Vec<Problem>), ConfigError> {
    let src = if overrides_source.is_empty() { source_name } else { overrides_source };
    let mut override_problems = Vec::new();
    for (key, value) in overrides {
        if let Err(allowed) = apply_override(&mut table, key, value.clone()) {
            override_problems.push(Problem { key: format!("overrides.\"{key}\""), value: value.to_string(), allowed });
        }
    }
    if !override_problems.is_empty() {
        return Err(ConfigError { source_name: src.to_string(), problems: override_problems });
    }
    // A problem with a value an override set (of type at deserialisation, of range at validation) says so,
    // with the value given: the overrides (a scenario file, the env's arguments) wrote it, not the file.
    let (config, mut problems) = deserialize_collecting::<SystemConfig>(toml::Value::Table(table), source_name);
    if let Some(config) = &config {
        problems.extend(config.validate());
    }
    for p in &mut problems {
        if let Some((_, v)) = overrides.iter().find(|(k, _)| *k == p.key) {
            if p.value.is_empty() {
                p.value = v.to_string();
            }
            p.allowed.push_str(&format!(" (set by [overrides] in {overrides_source})"));
        }
    }
    Ok((config, problems))
}
