//! The system configuration from TOML: file -> table -> overrides applied by dotted path -> typed
//! structs (unknown keys refused, the key path kept on every error) -> range checks, so an override is
//! checked exactly like a value written in the file.

use std::path::Path;

use crate::config::SystemConfig;
use crate::error::ConfigError;
use crate::io::toml::{apply_override, deserialize, parse_table, read_table, Override};

impl SystemConfig {
    /// Parses and checks a system file with no overrides.
    pub fn from_file(path: &Path) -> Result<SystemConfig, ConfigError> {
        load_system(path, &[], "")
    }

    /// Parses and checks TOML text; `source_name` names it in errors.
    pub fn from_toml_str(text: &str, source_name: &str) -> Result<SystemConfig, ConfigError> {
        from_table(parse_table(text, source_name)?, &[], source_name, "")
    }
}

/// Loads `path`, applies `overrides` and checks the result. `overrides_source` names where the overrides
/// came from (a scenario file), so an error in one points there.
pub fn load_system(path: &Path, overrides: &[Override], overrides_source: &str) -> Result<SystemConfig, ConfigError> {
    from_table(read_table(path, "system")?, overrides, &path.display().to_string(), overrides_source)
}

fn from_table(
    mut table: toml::Table,
    overrides: &[Override],
    source_name: &str,
    overrides_source: &str,
) -> Result<SystemConfig, ConfigError> {
    for (key, value) in overrides {
        apply_override(&mut table, key, value.clone()).map_err(|allowed| {
            let src = if overrides_source.is_empty() { source_name } else { overrides_source };
            ConfigError::single(src, format!("overrides.\"{key}\""), value.to_string(), allowed)
        })?;
    }
    // A problem with a value an override set (of type at deserialisation, of range at validation) says so,
    // with the value given: the overrides (a scenario file, the env's arguments) wrote it, not the file.
    let mark = |problems: &mut [crate::error::Problem]| {
        for p in problems {
            if let Some((_, v)) = overrides.iter().find(|(k, _)| *k == p.key) {
                if p.value.is_empty() {
                    p.value = v.to_string();
                }
                p.allowed.push_str(&format!(" (set by [overrides] in {overrides_source})"));
            }
        }
    };
    let config: SystemConfig = deserialize(toml::Value::Table(table), source_name).map_err(|mut e| {
        mark(&mut e.problems);
        e
    })?;
    let mut problems = config.validate();
    if !problems.is_empty() {
        mark(&mut problems);
        return Err(ConfigError { source_name: source_name.to_string(), problems });
    }
    Ok(config)
}
