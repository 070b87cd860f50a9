//! Name lookup, once: where the `configs/` folder is, and which file a system name means.

use std::path::{Path, PathBuf};

use crate::error::ConfigError;
use crate::io::packaged::packaged_config_dir;

/// The system file `system` means, and the `configs/` folder found on the way ([`find_config_dir`] from
/// `base_dir`: a scenario's folder, else the working directory); the error names `source` and `system`.
/// Every command and the env look systems up through this.
pub fn system_file(
    system: &str,
    base_dir: &Path,
    config_dir: Option<&Path>,
    source: &str,
) -> Result<(PathBuf, Option<PathBuf>), ConfigError> {
    let dir = find_config_dir(config_dir, base_dir);
    let file = resolve_system_path(system, base_dir, dir.as_deref())
        .map_err(|allowed| ConfigError::single(source, "system", format!("\"{system}\""), allowed))?;
    Ok((file, dir))
}

/// The working directory, as the base of relative system files and of the config-dir lookup.
pub fn working_dir() -> PathBuf {
    std::env::current_dir().unwrap_or_else(|_| PathBuf::from("."))
}

/// The `configs/` folder, looked up in one order everywhere (scenarios, evaluate, the env, the bindings):
///
/// 1. `explicit` (a `config_dir` argument or `--config-dir`);
/// 2. `$DEEPSEA_CONFIG_DIR`;
/// 3. from `start` (a scenario file's folder, else the working directory) upward: an ancestor named
///    `configs`, or a `configs/` beside an ancestor, that holds `system/` (so a checkout's own configs
///    are used when running inside it);
/// 4. the same from the working directory;
/// 5. the defaults packaged in this build ([`packaged_config_dir`]: the repository's `configs/` as it was
///    when built), so an installed wheel works from any folder.
///
/// None only when nothing is found and the packaged defaults cannot be written out; the error is then
/// the caller's, naming what it looked up.
pub fn find_config_dir(explicit: Option<&Path>, start: &Path) -> Option<PathBuf> {
    if let Some(dir) = explicit {
        return Some(dir.to_path_buf());
    }
    if let Some(dir) = std::env::var_os("DEEPSEA_CONFIG_DIR").filter(|d| !d.is_empty()) {
        return Some(PathBuf::from(dir));
    }
    let cwd = std::env::current_dir().unwrap_or_else(|_| PathBuf::from("."));
    configs_above(start).or_else(|| configs_above(&cwd)).or_else(packaged_config_dir)
}

/// An ancestor of `start` named `configs`, or a `configs/` beside one, holding `system/`.
fn configs_above(start: &Path) -> Option<PathBuf> {
    let start = start.canonicalize().unwrap_or_else(|_| start.to_path_buf());
    start.ancestors().find_map(|ancestor| {
        if ancestor.file_name().is_some_and(|n| n == "configs") && ancestor.join("system").is_dir() {
            return Some(ancestor.to_path_buf());
        }
        let beside = ancestor.join("configs");
        beside.join("system").is_dir().then_some(beside)
    })
}

/// Resolves a `system` value: a path (anything with a `/` or ending in `.toml`, relative to `base_dir`)
/// or a name in `config_dir/system/`.
pub fn resolve_system_path(system: &str, base_dir: &Path, config_dir: Option<&Path>) -> Result<PathBuf, String> {
    if system.contains('/') || system.ends_with(".toml") {
        let p = Path::new(system);
        let p = if p.is_absolute() { p.to_path_buf() } else { base_dir.join(p) };
        return if p.is_file() { Ok(p) } else { Err(format!("no system file at {}", p.display())) };
    }
    let dir = config_dir.ok_or_else(|| {
        format!(
            "cannot find a configs/ folder to look up system \"{system}\" (searched the ancestors of {}; set DEEPSEA_CONFIG_DIR or give a path)",
            base_dir.display()
        )
    })?;
    let p = dir.join("system").join(format!("{system}.toml"));
    if p.is_file() {
        return Ok(p);
    }
    let mut names: Vec<String> = std::fs::read_dir(dir.join("system"))
        .map(|rd| {
            rd.filter_map(|e| e.ok())
                .filter_map(|e| e.path().file_stem().map(|s| s.to_string_lossy().into_owned()))
                .collect()
        })
        .unwrap_or_default();
    names.sort();
    Err(format!("no system named \"{system}\" in {}; known: {}", dir.join("system").display(), names.join(", ")))
}
