//! Path files (`configs/paths/*.toml`): waypoints, or the random lane generator's ranges.

use std::path::Path;

use crate::error::ConfigError;
use crate::io::toml::read_typed;
use crate::system::{LaneGeneratorFile, LaneGeneratorSpec, MiningPath, PathSpec};

impl MiningPath {
    pub fn from_file(path: &Path) -> Result<Self, ConfigError> {
        let spec: PathSpec = read_typed(path, "path")?;
        Self::new(&spec, &path.display().to_string())
    }
}

impl LaneGeneratorSpec {
    pub fn from_file(path: &Path) -> Result<Self, ConfigError> {
        let file: LaneGeneratorFile = read_typed(path, "generator")?;
        Self::checked(file.random, &path.display().to_string())
    }
}
