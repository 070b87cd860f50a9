//! The default configs carried inside the build (systems, paths, env and training configs, scenarios;
//! embedded from the repository's `configs/` by build.rs), for installs that have no checkout: written out
//! once into a folder named by their content, so every path-based reader uses them unchanged.

use std::path::{Path, PathBuf};

include!(concat!(env!("OUT_DIR"), "/packaged_configs.rs"));

/// FNV-1a over every path and content: names the folder, so a build with other defaults never reads
/// files written by this one.
fn content_hash() -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for (path, text) in FILES {
        for b in path.bytes().chain([0]).chain(text.bytes()).chain([0]) {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    }
    h
}

/// Where the packaged configs go: `$XDG_CACHE_HOME` or `~/.cache`, else the temporary folder.
fn cache_root() -> PathBuf {
    let xdg = std::env::var_os("XDG_CACHE_HOME").filter(|d| !d.is_empty()).map(PathBuf::from);
    let home = std::env::var_os("HOME").filter(|d| !d.is_empty()).map(|h| PathBuf::from(h).join(".cache"));
    xdg.or(home).unwrap_or_else(std::env::temp_dir)
}

/// The packaged defaults as a `configs/` folder, written on first use (to a temporary sibling, then
/// renamed, so a concurrent process never sees half of it); None if no folder could be written. Found
/// once per process: every lookup that falls through to the defaults (each env, each evaluate) asks.
pub fn packaged_config_dir() -> Option<PathBuf> {
    static DIR: std::sync::OnceLock<Option<PathBuf>> = std::sync::OnceLock::new();
    DIR.get_or_init(write_out).clone()
}

fn write_out() -> Option<PathBuf> {
    let hash = content_hash();
    let name = format!("configs-{}-{hash:016x}", env!("CARGO_PKG_VERSION"));
    for root in [cache_root().join("deepsea-gym"), std::env::temp_dir().join("deepsea-gym")] {
        let dir = root.join(&name);
        if dir.join("system").is_dir() || write_all(&root, &dir, hash).is_ok() {
            return Some(dir);
        }
    }
    None
}

fn write_all(root: &Path, dir: &Path, hash: u64) -> std::io::Result<()> {
    std::fs::create_dir_all(root)?;
    let staging = root.join(format!(".staging-{}-{hash:016x}", std::process::id()));
    for (path, text) in FILES {
        let file = staging.join(path);
        std::fs::create_dir_all(file.parent().expect("a file has a folder"))?;
        std::fs::write(file, text)?;
    }
    match std::fs::rename(&staging, dir) {
        Ok(()) => Ok(()),
        // Another process got there first: its copy is the same content.
        Err(_) if dir.join("system").is_dir() => {
            let _ = std::fs::remove_dir_all(&staging);
            Ok(())
        }
        Err(e) => {
            let _ = std::fs::remove_dir_all(&staging);
            Err(e)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn carries_every_default_and_writes_them_out_as_they_are() {
        let names: Vec<&str> = FILES.iter().map(|(p, _)| *p).collect();
        for needed in [
            "system/paper.toml",
            "paths/mode_I.toml",
            "paths/mode_II.toml",
            "paths/random.toml",
            "env/mining.toml",
            "train/ppo.toml",
        ] {
            assert!(names.contains(&needed), "{needed} not packaged: {names:?}");
        }
        let dir = packaged_config_dir().expect("a writable cache or temporary folder");
        for (path, text) in FILES {
            assert_eq!(std::fs::read_to_string(dir.join(path)).unwrap(), *text, "{path}");
        }
        let checkout =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join("configs").join("system").join("paper.toml");
        assert_eq!(
            std::fs::read_to_string(checkout).unwrap(),
            std::fs::read_to_string(dir.join("system/paper.toml")).unwrap()
        );
    }
}
