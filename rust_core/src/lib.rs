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

    /// The hose's lower end of the default system: 50 m from the ship, 3 m above the seafloor.
    pub fn default_hose_anchor(config: &SystemConfig) -> nalgebra::Vector3<f64> {
        nalgebra::Vector3::new(50.0, 0.0, -config.water.depth_m + 3.0)
    }

    /// A uniform current of `speed_m_s` across the ship-miner plane (towards +y).
    pub fn cross_current(speed_m_s: f64) -> crate::physics::CurrentProfile {
        use crate::physics::{CurrentPoint, CurrentProfile};
        CurrentProfile::new(&[CurrentPoint { depth_m: 0.0, speed_m_s, direction_deg: 90.0 }])
    }

    /// An example of studies' `main`: runs the study its first argument names, or lists them and exits 2.
    pub fn run_study(example: &str, studies: &[(&str, fn())]) {
        let wanted = std::env::args().nth(1);
        match studies.iter().find(|(name, _)| Some(*name) == wanted.as_deref()) {
            Some((_, study)) => study(),
            None => {
                let names: Vec<&str> = studies.iter().map(|(name, _)| *name).collect();
                eprintln!("usage: {example} <study>; one of: {}", names.join(", "));
                std::process::exit(2);
            }
        }
    }

    /// A `solver.miner_integrator` by its name in the config ("backward_euler", "tr_bdf2"), for the studies'
    /// command lines.
    pub fn miner_integrator(name: &str) -> crate::config::MinerIntegrator {
        toml::Value::String(name.to_string()).try_into().unwrap_or_else(|e| panic!("a miner integrator: {e}"))
    }

    /// `configs/system/paper.toml`, loaded and checked.
    pub fn paper_config() -> SystemConfig {
        SystemConfig::from_file(&configs_dir().join("system").join("paper.toml")).expect("paper.toml loads")
    }

    /// A fixed xorshift64 stream of numbers uniform in [-1, 1), the same on every machine and build (the
    /// random track commands of the tests and studies).
    pub struct Uniform(pub u64);

    impl Uniform {
        pub fn sample(&mut self) -> f64 {
            let s = &mut self.0;
            *s ^= *s << 13;
            *s ^= *s >> 7;
            *s ^= *s << 17;
            ((*s >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        }
    }

    /// A track "spins" when its slip stays over `SPIN_SLIP` for `SPIN_S` or more on end: the turn that
    /// does not turn, which the baseline's normal turns (under 2 s over 50 %) never reach.
    pub const SPIN_SLIP: f64 = 0.5;
    pub const SPIN_S: f64 = 10.0;

    /// The longest stretch in which a track slipped over `SPIN_SLIP`, fed one step at a time.
    #[derive(Debug, Default)]
    pub struct SpinWatch {
        spinning_s: f64,
        pub longest_s: f64,
    }

    impl SpinWatch {
        pub fn observe(&mut self, tracks: &[crate::physics::TrackLoad], dt_s: f64) {
            self.spinning_s =
                if tracks.iter().any(|t| t.slip.abs() > SPIN_SLIP) { self.spinning_s + dt_s } else { 0.0 };
            self.longest_s = self.longest_s.max(self.spinning_s);
        }

        pub fn spun(&self) -> bool {
            self.longest_s >= SPIN_S
        }
    }
}
