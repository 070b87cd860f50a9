//! The reinforcement-learning environment's core: actions scaled to the drives, observations in the
//! path frame, named reward terms, termination, domain randomisation, seeding and autoreset (same step or next),
//! for N environments stepped together on the system's worker pool. Knows nothing of Python or of text
//! (reading the env config and its arguments is [`crate::io::env`]'s); `deepsea_gym` puts the Gymnasium
//! and Stable-Baselines3 front-ends on it.
//!
//! - `config`: [`EnvConfig`] (the typed `configs/env/mining.toml`) and its allowed ranges, [`EnvSpec`],
//!   [`TaskConfig`] (the path-following task's turn observation and penalty cap).
//! - `actions`: what an action means ([`ActionMode`], [`ResidualScale`]), clipping, the drives' limits.
//! - `observation`: the observation table ([`OBSERVATION`]: name, unit, scale of every entry).
//! - `reward`: the reward's named terms and weights ([`RewardTerms`]), the hose's cost-free band.
//! - `cost`: the constraint cost's named terms ([`CostTerms`]) and thresholds ([`CostConfig`]).
//! - `randomize`: the randomisation ranges and the uniform draw.
//! - `episode`: an episode's path and conditions drawn from the spec and the env's stream.
//! - `check`: the range check the config's sections share.
//! - `termination`: the episode's own endings (stall, a tighter off-path band; [`TerminationConfig`]).
//! - `vec_env`: [`VecEnvCore`], the N environments, their streams, steps and resets.

mod actions;
mod check;
mod config;
mod cost;
mod episode;
mod observation;
mod randomize;
mod reward;
mod termination;
mod vec_env;

pub use actions::{
    baseline_action, quoted_or, ActionMode, ResidualScale, ACT, HEADING_DEMAND_MAX_DEG, YAW_RATE_BAND_RAD_S,
    YAW_RATE_DEMAND_MAX_RAD_S,
};
pub use config::{EnvConfig, EnvSpec, PathSource, TaskConfig, MAX_EPISODE_STEPS_ALLOWED};
pub use cost::{CostConfig, CostTerms, COST_TERMS};
pub use observation::{
    ObservationEntry, Scale, OBS, OBSERVATION, OBSERVATION_BOUND, OBSERVATION_NAMES, OBS_BASE, TURN_ENTRIES,
};
pub(crate) use randomize::draw;
pub use randomize::{
    RandomizeRanges, CURRENT_DIRECTION_DEG, CURRENT_SPEED_M_S, CURRENT_TURN_WITH_DEPTH_DEG, INITIAL_CROSS_TRACK_M,
    INITIAL_HEADING_DEG, OPTIONAL_RANDOMIZE_KEYS,
};
pub use reward::{HoseBand, RewardTerms, RewardWeights, PENALTY_TERM_NAMES, REWARD_TERMS};
pub use termination::{TerminationConfig, OFF_PATH, STALL};
pub use vec_env::{Autoreset, Progress, RngState, StepResult, VecEnvCore};
