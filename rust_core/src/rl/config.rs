//! The env's typed config (`configs/env/mining.toml`, read by [`crate::io::env`]) and its allowed ranges.

use serde::{Deserialize, Serialize};

use super::actions::{ActionMode, ResidualScale};
use super::cost::CostConfig;
use super::randomize::RandomizeRanges;
use super::reward::{HoseBand, RewardWeights};
use super::termination::TerminationConfig;
use crate::config::SystemConfig;
use crate::error::Problem;
use crate::system::{LaneGeneratorSpec, MiningPath};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvConfig {
    pub control_dt_s: f64,
    pub max_episode_steps: u32,
    pub reward: RewardWeights,
    pub hose_band: HoseBand,
    pub randomize: RandomizeRanges,
    pub residual: ResidualScale,
    pub cost: CostConfig,
    /// The episode's own endings; absent from a file: all off.
    #[serde(default)]
    pub termination: TerminationConfig,
    /// What the task gives the learner beyond the base observation and reward; absent from a file: nothing.
    #[serde(default)]
    pub task: TaskConfig,
}

/// `configs/env/mining.toml [task]`: the path-following task's additions, off by default so that the
/// older ids step as they did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TaskConfig {
    /// Append the turn entries to the observation ([`TURN_ENTRIES`](crate::rl::TURN_ENTRIES)): the distance to
    /// the next turn and its signed angle, the curvature ahead and the metres left.
    pub turn_observation: bool,
    /// The most the penalty terms (cross_track, heading, lift_deflection, hose_force, action_rate) take
    /// together in one step, in reward units after their weights; beyond it they are scaled down together
    /// (each keeps its share in `info["reward_terms"]`). 0: no cap.
    pub penalty_cap: f64,
}

/// The largest penalty cap, in reward units per step.
const PENALTY_CAP_MAX: f64 = 1e6;

impl TaskConfig {
    fn check(&self, problems: &mut Vec<Problem>) {
        let c = self.penalty_cap;
        if !(c.is_finite() && (0.0..=PENALTY_CAP_MAX).contains(&c)) {
            problems.push(Problem {
                key: "task.penalty_cap".into(),
                value: c.to_string(),
                allowed: format!("must be 0 (no cap) or in (0, {PENALTY_CAP_MAX}] per step"),
            });
        }
    }
}

/// What `max_episode_steps` may be (it counts steps in a u32).
pub const MAX_EPISODE_STEPS_ALLOWED: &str = "must be an integer from 1 to 4294967295";

impl EnvConfig {
    /// Every value outside its allowed range, by dotted key.
    pub fn validate(&self) -> Vec<Problem> {
        let mut problems = Vec::new();
        if !(self.control_dt_s > 0.0 && self.control_dt_s <= 60.0) {
            problems.push(Problem {
                key: "control_dt_s".into(),
                value: self.control_dt_s.to_string(),
                allowed: "must be in (0, 60] s".into(),
            });
        }
        if self.max_episode_steps == 0 {
            problems.push(Problem {
                key: "max_episode_steps".into(),
                value: "0".into(),
                allowed: MAX_EPISODE_STEPS_ALLOWED.into(),
            });
        }
        self.reward.check(&mut problems);
        self.hose_band.check(&mut problems);
        self.randomize.check(&mut problems);
        self.residual.check(&mut problems);
        self.cost.check(&mut problems);
        self.termination.check(&mut problems);
        self.task.check(&mut problems);
        problems
    }
}

/// Where an environment's paths come from.
#[derive(Debug, Clone)]
pub enum PathSource {
    Fixed(MiningPath),
    /// A fresh pattern every episode, its seed drawn from the environment's stream.
    Random(LaneGeneratorSpec),
}

#[derive(Debug, Clone)]
pub struct EnvSpec {
    pub system: SystemConfig,
    pub path: PathSource,
    pub env: EnvConfig,
    pub randomize: bool,
    pub action_mode: ActionMode,
}
