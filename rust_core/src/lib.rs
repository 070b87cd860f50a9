//! deepsea_core: physics, configuration and scenario running of the deepsea-gym deep-ocean mining
//! simulator. Pure Rust; the Python bindings live in the `py_env` crate and hold no physics.
//!
//! One module per physical part: [`terrain`] (seafloor and sediment mechanics), [`miner`] (the tracked
//! vehicle). [`config`] loads and checks the system, [`scenario`] runs scripted scenarios, [`bench`]
//! measures speed, [`validation`] compares the model with closed forms (`deepsea validate`'s level 1).

pub mod batch;
pub mod bench;
pub mod config;
pub mod controller;
pub mod coupling;
pub mod episode;
pub mod error;
pub mod evaluate;
pub mod limits;
pub mod linalg;
pub mod miner;
pub mod ocean;
pub mod path;
pub mod rl;
pub mod pipe;
pub mod ship;
pub mod scenario;
pub mod terrain;
pub mod validation;

pub use config::SystemConfig;
pub use error::{ConfigError, Error, Problem, Result};

/// Helpers shared by the unit and integration tests.
#[doc(hidden)]
pub mod test_support {
    use std::path::PathBuf;

    use crate::config::SystemConfig;

    /// The repository's `configs/` folder.
    pub fn configs_dir() -> PathBuf {
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..").join("configs")
    }

    /// `configs/system/paper.toml`, loaded and checked.
    pub fn paper_config() -> SystemConfig {
        SystemConfig::from_file(&configs_dir().join("system").join("paper.toml")).expect("paper.toml loads")
    }
}
