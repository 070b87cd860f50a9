//! deepsea_core: the physics, operation, RL core and configuration of the deepsea-gym deep-ocean mining
//! simulator (ship, lift pipe, buffer, hose with buoyancy modules, seafloor tracked miner). Pure Rust;
//! the Python bindings live in the `py_env` crate and hold no physics.
//!
//! The layers, each depending only on those above it in this list:
//!
//! - [`error`]: the structured errors every layer returns.
//! - [`math`]: the block-tridiagonal solver and angles.
//! - [`config`]: the typed system parameters and their allowed ranges (no text: reading is [`io`]'s).
//! - [`physics`]: ocean, terrain, miner, ship, pipeline, coupling.
//! - [`system`]: paths, the baseline controller, limits, an episode, the batch and its worker pool.
//! - [`rl`]: actions, observations, reward terms, randomisation and the vector-env core.
//! - [`io`]: text to typed values, once: TOML and overrides, system and env configs, name lookup and
//!   the packaged default configs, scenario and sweep files, output columns.
//! - [`run`]: the runners behind the commands: scenarios, evaluate, sweeps, bench, validation.

pub mod config;
pub mod error;
pub mod io;
pub mod math;
pub mod physics;
pub mod rl;
pub mod run;
pub mod system;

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
