//! The reinforcement-learning environment's core: actions scaled to the drives, observations in the
//! path frame, named reward terms, termination, domain randomisation, seeding and same-step autoreset,
//! for N environments stepped together on a rayon pool. Knows nothing of Python; `deepsea_gym` puts the
//! Gymnasium and Stable-Baselines3 front-ends on it.
//!
//! Every environment has its own ChaCha8 stream (seeded from its seed, stream = its index), advanced by
//! its resets only, and its own task per step: results are the same bit for bit whatever the thread count.

use std::path::Path;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::config::SystemConfig;
use crate::system::episode::{Episode, Status};
use crate::error::{ConfigError, Error, Problem, Result};
use crate::physics::ocean::CurrentProfile;
use crate::system::path::{LaneGeneratorSpec, MiningPath};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvConfig {
    pub control_dt_s: f64,
    pub max_episode_steps: u32,
    pub reward: RewardWeights,
    pub hose_band: HoseBand,
    pub randomize: RandomizeRanges,
    pub residual: ResidualScale,
}

/// How far a residual action of 1 moves the baseline's command, m/s.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ResidualScale {
    /// The tracks' correction is split into the pair's mean, (a_left + a_right) / 2 × this (drives the
    /// miner faster or slower) ...
    pub track_mean_m_s: f64,
    /// ... and their half difference, (a_right - a_left) / 2 × this (turns it). Equal scales make it a
    /// plain per-track correction; separate ones because in this sediment a small track difference does
    /// not turn the miner at all (MODEL.md's lateral shear), while a change of the pair's speed is safe.
    pub track_difference_m_s: f64,
    /// The ship's velocity along the path at the miner's projection.
    pub ship_along_m_s: f64,
    /// Across it (to the left): separate, because a sideways tow is what swings the hose across the miner.
    pub ship_across_m_s: f64,
}

/// Weight of each reward term, by the term's name.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RewardWeights {
    pub progress: f64,
    pub cross_track: f64,
    pub heading: f64,
    pub lift_deflection: f64,
    pub hose_force: f64,
    pub action_rate: f64,
    pub limit: f64,
    pub completion: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HoseBand {
    pub long_n: [f64; 2],
    pub lat_n: [f64; 2],
    pub vert_n: [f64; 2],
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RandomizeRanges {
    pub sediment_phi_deg: [f64; 2],
    pub sediment_cohesion_pa: [f64; 2],
    pub sediment_k_phi_factor: [f64; 2],
    /// At the surface.
    pub current_speed_m_s: [f64; 2],
    pub heave_amplitude_m: [f64; 2],
    pub initial_cross_track_m: [f64; 2],
    pub initial_heading_deg: [f64; 2],
    /// At the seafloor; the velocity is linear in depth between the two.
    pub current_bottom_speed_m_s: [f64; 2],
    /// The surface current's direction from the miner's initial heading, degrees.
    pub current_direction_deg: [f64; 2],
    /// How far the direction turns from the surface to the seafloor, degrees.
    pub current_turn_with_depth_deg: [f64; 2],
}

pub const REWARD_TERMS: [&str; 8] = ["progress", "cross_track", "heading", "lift_deflection", "hose_force", "action_rate", "limit", "completion"];

/// Observation entries, in order; the README's observation table gives each one's unit and scale.
pub const OBSERVATION_NAMES: [&str; 30] = [
    "cross_track",
    "heading_error_sin",
    "heading_error_cos",
    "miner_forward_speed",
    "miner_lateral_speed",
    "miner_yaw_rate",
    "slip_left",
    "slip_right",
    "track_speed_left",
    "track_speed_right",
    "preview_5m_ahead",
    "preview_5m_left",
    "preview_15m_ahead",
    "preview_15m_left",
    "preview_30m_ahead",
    "preview_30m_left",
    "path_curvature",
    "miner_from_buffer_along",
    "miner_from_buffer_across",
    "miner_from_ship_along",
    "miner_from_ship_across",
    "ship_velocity_along",
    "ship_velocity_across",
    "lift_deflection",
    "lift_deflection_rate",
    "hose_force_long",
    "hose_force_lat",
    "hose_force_vert",
    "hose_top_tension",
    "progress",
];
pub const OBS: usize = OBSERVATION_NAMES.len();
/// Every observation entry lies in ±this (entries are scaled to order one; the bound only catches states
/// far outside the model's domain, whose episodes a limit ends anyway).
pub const OBSERVATION_BOUND: f64 = 100.0;
pub const ACT: usize = 4;
const PREVIEW_M: [f64; 3] = [5.0, 15.0, 30.0];

fn check_range(problems: &mut Vec<Problem>, key: &str, r: [f64; 2], lo: f64, hi: f64) {
    if !(r[0] >= lo && r[1] >= r[0] && r[1] <= hi) {
        problems.push(Problem { key: key.into(), value: format!("{r:?}"), allowed: format!("must be [min, max] with {lo} <= min <= max <= {hi}") });
    }
}

impl EnvConfig {
    /// Reads `path`, then applies `reward` weights, `randomize` ranges, `residual` scales and `hose_band`
    /// ranges by name (JSON objects).
    pub fn load(path: &Path, reward_json: Option<&str>, randomize_json: Option<&str>) -> std::result::Result<Self, ConfigError> {
        Self::load_with(path, &[("reward", reward_json), ("randomize", randomize_json)])
    }

    /// [`Self::load`] for any of the sections `reward`, `randomize`, `residual` and `hose_band`.
    pub fn load_with(path: &Path, sections: &[(&str, Option<&str>)]) -> std::result::Result<Self, ConfigError> {
        let source = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| ConfigError::single(&source, "(file)", "", format!("cannot read the env config: {e}")))?;
        let mut table: toml::Table =
            text.parse().map_err(|e: toml::de::Error| ConfigError::single(&source, "(file)", "", format!("is not valid TOML: {}", e.to_string().trim())))?;
        for &(section, json) in sections {
            let Some(json) = json else { continue };
            let given: serde_json::Map<String, serde_json::Value> = serde_json::from_str(json)
                .map_err(|e| ConfigError::single("<env kwargs>", section, json, format!("must be a dict of names to values: {e}")))?;
            let Some(toml::Value::Table(target)) = table.get_mut(section) else {
                return Err(ConfigError::single(&source, section, "", "is missing"));
            };
            for (name, value) in given {
                if !target.contains_key(&name) {
                    let mut known: Vec<&str> = target.keys().map(String::as_str).collect();
                    known.sort();
                    return Err(ConfigError::single("<env kwargs>", format!("{section}[\"{name}\"]"), value.to_string(), format!("is not a {section} name; known: {}", known.join(", "))));
                }
                let v: toml::Value = serde_json::from_value(value.clone())
                    .map_err(|e| ConfigError::single("<env kwargs>", format!("{section}[\"{name}\"]"), value.to_string(), e.to_string()))?;
                let v = match v {
                    toml::Value::Integer(i) => toml::Value::Float(i as f64),
                    toml::Value::Array(a) => toml::Value::Array(a.into_iter().map(|x| if let toml::Value::Integer(i) = x { toml::Value::Float(i as f64) } else { x }).collect()),
                    other => other,
                };
                target.insert(name, v);
            }
        }
        let config: EnvConfig = serde_path_to_error::deserialize(toml::Value::Table(table)).map_err(|e| {
            let message = e.inner().to_string();
            ConfigError::single(&source, e.path().to_string(), "", message.lines().next().unwrap_or("").to_string())
        })?;
        let mut problems = Vec::new();
        if !(config.control_dt_s > 0.0 && config.control_dt_s <= 60.0) {
            problems.push(Problem { key: "control_dt_s".into(), value: config.control_dt_s.to_string(), allowed: "must be in (0, 60] s".into() });
        }
        if config.max_episode_steps == 0 {
            problems.push(Problem { key: "max_episode_steps".into(), value: "0".into(), allowed: "must be >= 1".into() });
        }
        let w = config.reward;
        for (name, v) in REWARD_TERMS.iter().zip([w.progress, w.cross_track, w.heading, w.lift_deflection, w.hose_force, w.action_rate, w.limit, w.completion]) {
            if !v.is_finite() {
                problems.push(Problem { key: format!("reward.{name}"), value: v.to_string(), allowed: "must be a finite weight".into() });
            }
        }
        let b = config.hose_band;
        for (name, r) in [("long_n", b.long_n), ("lat_n", b.lat_n), ("vert_n", b.vert_n)] {
            check_range(&mut problems, &format!("hose_band.{name}"), r, -1e7, 1e7);
        }
        let r = config.randomize;
        check_range(&mut problems, "randomize.sediment_phi_deg", r.sediment_phi_deg, 0.0, 44.0);
        check_range(&mut problems, "randomize.sediment_cohesion_pa", r.sediment_cohesion_pa, 0.0, 1e6);
        check_range(&mut problems, "randomize.sediment_k_phi_factor", r.sediment_k_phi_factor, 0.0, 100.0);
        check_range(&mut problems, "randomize.current_speed_m_s", r.current_speed_m_s, 0.0, 2.0);
        check_range(&mut problems, "randomize.heave_amplitude_m", r.heave_amplitude_m, 0.0, 10.0);
        check_range(&mut problems, "randomize.initial_cross_track_m", r.initial_cross_track_m, -20.0, 20.0);
        check_range(&mut problems, "randomize.initial_heading_deg", r.initial_heading_deg, -90.0, 90.0);
        check_range(&mut problems, "randomize.current_bottom_speed_m_s", r.current_bottom_speed_m_s, 0.0, 2.0);
        check_range(&mut problems, "randomize.current_direction_deg", r.current_direction_deg, -360.0, 360.0);
        // The static start is verified (deepsea bench static) for turns up to 90 degrees.
        check_range(&mut problems, "randomize.current_turn_with_depth_deg", r.current_turn_with_depth_deg, -90.0, 90.0);
        let residual = config.residual;
        for (name, v) in [
            ("residual.track_mean_m_s", residual.track_mean_m_s),
            ("residual.track_difference_m_s", residual.track_difference_m_s),
            ("residual.ship_along_m_s", residual.ship_along_m_s),
            ("residual.ship_across_m_s", residual.ship_across_m_s),
        ] {
            if !(v >= 0.0 && v <= 2.0) {
                problems.push(Problem { key: name.into(), value: v.to_string(), allowed: "must be in [0, 2] m/s".into() });
            }
        }
        if !problems.is_empty() {
            return Err(ConfigError { source_name: source, problems });
        }
        Ok(config)
    }
}

/// Where an environment's paths come from.
#[derive(Debug, Clone)]
pub enum PathSource {
    Fixed(MiningPath),
    /// A fresh pattern every episode, its seed drawn from the environment's stream.
    Random(LaneGeneratorSpec),
}

/// What an action means.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ActionMode {
    /// The action is the command: tracks × the drive's top speed, ship (path frame) × the ship's.
    Direct,
    /// The action corrects the baseline controller's command, recomputed every pipeline step: the
    /// tracks by their mean and half difference × `residual.track_mean_m_s` / `track_difference_m_s`,
    /// the ship (path frame) × `residual.ship_along_m_s` / `ship_across_m_s`; the sum is held to the
    /// drives' limits (flagged in `ship_speed_limited` / `tracks_limited`). A zero action is the baseline.
    Residual,
}

#[derive(Debug, Clone)]
pub struct EnvSpec {
    pub system: SystemConfig,
    pub path: PathSource,
    pub env: EnvConfig,
    pub randomize: bool,
    pub action_mode: ActionMode,
}

/// An environment's stream, as plain numbers (for pickling): seed, stream, word position.
pub type RngState = ([u8; 32], u64, u128);

#[derive(Debug, Clone)]
struct Slot {
    rng: ChaCha8Rng,
    /// The stream before the current episode's reset drew from it, and the actions since: enough to
    /// rebuild the episode exactly by replaying.
    rng_at_reset: ChaCha8Rng,
    actions: Vec<[f32; ACT]>,
    previous_action: [f64; ACT],
    steps: u32,
    previous_s_m: f64,
    previous_deflection_deg: f64,
    episode_return: f64,
    episode_seed_path: Option<u64>,
}

/// What one environment's step produced.
#[derive(Debug, Clone, Default)]
pub struct StepResult {
    pub reward: f64,
    pub terms: [f64; 8],
    pub terminated: bool,
    pub truncated: bool,
    pub is_success: bool,
    /// Action components outside [-1, 1] that were clipped this step.
    pub actions_clipped: u32,
    /// The ship's asked speed was above its limit and was scaled down.
    pub ship_speed_limited: bool,
    /// A residual command asked a track for more than its top speed and was held to it.
    pub tracks_limited: bool,
    /// When the episode ended: its observation before any autoreset, its return and length.
    pub final_observation: Option<[f32; OBS]>,
    pub episode_return: f64,
    pub episode_length: u32,
    pub status: &'static str,
    /// Limit violations and a simulation failure, as text.
    pub violations: Vec<String>,
    pub failure: Option<String>,
    /// The same-step reset after the episode ended could not build the next episode.
    pub reset_error: Option<String>,
}

pub struct VecEnvCore {
    pub spec: EnvSpec,
    pub episodes: Vec<Episode>,
    slots: Vec<Slot>,
    pub observations: Vec<[f32; OBS]>,
    pool: rayon::ThreadPool,
    threads: usize,
    pool_pid: u32,
    /// The initial episode when nothing is drawn per episode (fixed path, no randomisation): a reset is
    /// then a copy instead of a static solve.
    initial: Option<Episode>,
    pub autoreset: bool,
    substeps: usize,
}

fn build_pool(threads: usize) -> Result<rayon::ThreadPool> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads.max(1))
        .build()
        .map_err(|e| Error::Simulation(format!("cannot start {threads} worker threads: {e}")))
}

/// Env `index`'s stream for `seed`: one ChaCha8 stream per env, so envs never share draws.
fn env_stream(seed: u64, index: usize) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(index as u64);
    rng
}

/// A uniform draw from `r`, or `r[0]` without touching the stream when the range is a single value (so a
/// pinned range leaves the stream as it was).
pub(crate) fn draw(rng: &mut ChaCha8Rng, r: [f64; 2]) -> f64 {
    if r[1] > r[0] {
        rng.random_range(r[0]..r[1])
    } else {
        r[0]
    }
}

impl VecEnvCore {
    pub fn new(spec: EnvSpec, num_envs: usize, threads: usize, autoreset: bool) -> Result<Self> {
        if num_envs == 0 {
            return Err(ConfigError::single("<env kwargs>", "num_envs", "0", "must be >= 1").into());
        }
        let substeps = (spec.env.control_dt_s / spec.system.solver.pipe_dt_s).round().max(1.0) as usize;
        let initial = match (&spec.path, spec.randomize) {
            (PathSource::Fixed(p), false) => Some(Episode::new(&spec.system, p.clone(), CurrentProfile::still())?),
            _ => None,
        };
        let slots = (0..num_envs)
            .map(|i| {
                let rng = env_stream(0, i);
                Slot {
                    rng_at_reset: rng.clone(),
                    rng,
                    actions: Vec::new(),
                    previous_action: [0.0; ACT],
                    steps: 0,
                    previous_s_m: 0.0,
                    previous_deflection_deg: 0.0,
                    episode_return: 0.0,
                    episode_seed_path: None,
                }
            })
            .collect();
        let mut core = VecEnvCore {
            spec,
            episodes: Vec::new(),
            slots,
            observations: vec![[0.0; OBS]; num_envs],
            pool: build_pool(threads)?,
            threads: threads.max(1),
            pool_pid: std::process::id(),
            initial,
            autoreset,
            substeps,
        };
        core.reset_all(None)?;
        Ok(core)
    }

    pub fn num_envs(&self) -> usize {
        self.slots.len()
    }

    pub fn threads(&self) -> usize {
        self.threads
    }

    /// A pool inherited through fork has no threads behind it: rebuild it in a new process.
    fn ensure_pool(&mut self) -> Result<()> {
        let pid = std::process::id();
        if pid != self.pool_pid {
            self.pool = build_pool(self.threads)?;
            self.pool_pid = pid;
        }
        Ok(())
    }

    /// Resets every environment; `seeds[i]` (if given) restarts env i's stream from that seed.
    pub fn reset_all(&mut self, seeds: Option<&[u64]>) -> Result<()> {
        if let Some(s) = seeds {
            if s.len() != self.num_envs() {
                return Err(ConfigError::single("<reset>", "seed", format!("{} seeds", s.len()), format!("must give one seed per env ({})", self.num_envs())).into());
            }
        }
        for (i, slot) in self.slots.iter_mut().enumerate() {
            if let Some(s) = seeds {
                slot.rng = env_stream(s[i], i);
            }
        }
        self.ensure_pool()?;
        let spec = &self.spec;
        let initial = &self.initial;
        use rayon::prelude::*;
        let slots = &mut self.slots;
        let built: Vec<Result<(Episode, [f32; OBS])>> =
            self.pool.install(|| slots.par_iter_mut().map(|slot| reset_slot(spec, initial.as_ref(), slot)).collect());
        let mut episodes = Vec::with_capacity(built.len());
        for (i, b) in built.into_iter().enumerate() {
            let (e, obs) = b.map_err(|e| Error::Simulation(format!("env {i}: reset: {e}")))?;
            self.observations[i] = obs;
            episodes.push(e);
        }
        self.episodes = episodes;
        Ok(())
    }

    /// Resets env `i` alone (its stream goes on unless `seed` restarts it).
    pub fn reset_one(&mut self, i: usize, seed: Option<u64>) -> Result<()> {
        let slot = &mut self.slots[i];
        if let Some(s) = seed {
            slot.rng = env_stream(s, i);
        }
        let (e, obs) = reset_slot(&self.spec, self.initial.as_ref(), slot)?;
        self.episodes[i] = e;
        self.observations[i] = obs;
        Ok(())
    }

    /// One control step of every env with `actions` (num_envs × 4, each in [-1, 1]; outside is clipped
    /// and counted, NaN or infinite is refused before anything moves).
    pub fn step(&mut self, actions: &[f32]) -> Result<Vec<StepResult>> {
        let n = self.num_envs();
        if actions.len() != n * ACT {
            return Err(ConfigError::single("<step>", "actions", format!("{} values", actions.len()), format!("must be num_envs x 4 = {} values", n * ACT)).into());
        }
        if let Some(k) = actions.iter().position(|a| !a.is_finite()) {
            return Err(ConfigError::single("<step>", format!("actions[{}][{}]", k / ACT, k % ACT), actions[k].to_string(), "must be a finite number (the action box is [-1, 1])").into());
        }
        self.ensure_pool()?;
        let spec = &self.spec;
        let initial = &self.initial;
        let autoreset = self.autoreset;
        let substeps = self.substeps;
        let episodes = &mut self.episodes;
        let slots = &mut self.slots;
        let observations = &mut self.observations;
        let work = |((e, slot), (obs, a)): ((&mut Episode, &mut Slot), (&mut [f32; OBS], &[f32]))| -> StepResult {
            let a: [f32; ACT] = [a[0], a[1], a[2], a[3]];
            let mut r = step_one(spec, e, slot, &a, substeps);
            *obs = observe(spec, e, slot);
            if r.terminated || r.truncated {
                r.final_observation = Some(*obs);
                r.episode_return = slot.episode_return;
                r.episode_length = slot.steps;
                if autoreset {
                    match reset_slot(spec, initial.as_ref(), slot) {
                        Ok((fresh, o)) => {
                            *e = fresh;
                            *obs = o;
                        }
                        Err(err) => r.reset_error = Some(err.to_string()),
                    }
                }
            }
            r
        };
        let results: Vec<StepResult> = if self.threads == 1 {
            episodes.iter_mut().zip(slots.iter_mut()).zip(observations.iter_mut().zip(actions.chunks(ACT))).map(work).collect()
        } else {
            use rayon::prelude::*;
            self.pool.install(|| {
                episodes.par_iter_mut().zip(slots.par_iter_mut()).zip(observations.par_iter_mut().zip(actions.par_chunks(ACT))).map(work).collect()
            })
        };
        if let Some((i, msg)) = results.iter().enumerate().find_map(|(i, r)| r.reset_error.as_ref().map(|m| (i, m))) {
            return Err(Error::Simulation(format!("env {i}: autoreset: {msg}")));
        }
        Ok(results)
    }

    /// Env i's stream before its current episode's reset, and the actions since (for pickling).
    pub fn record(&self, i: usize) -> (RngState, Vec<[f32; ACT]>) {
        let r = &self.slots[i].rng_at_reset;
        ((r.get_seed(), r.get_stream(), r.get_word_pos()), self.slots[i].actions.clone())
    }

    /// Rebuilds env i from a [`Self::record`]: reset from that stream, then the same actions again.
    pub fn restore(&mut self, i: usize, state: RngState, actions: &[[f32; ACT]]) -> Result<()> {
        let mut rng = ChaCha8Rng::from_seed(state.0);
        rng.set_stream(state.1);
        rng.set_word_pos(state.2);
        self.slots[i].rng = rng;
        self.reset_one(i, None)?;
        for a in actions {
            let spec = &self.spec;
            let r = step_one(spec, &mut self.episodes[i], &mut self.slots[i], a, self.substeps);
            self.observations[i] = observe(&self.spec, &self.episodes[i], &mut self.slots[i]);
            if r.terminated || r.truncated {
                break;
            }
        }
        Ok(())
    }

    pub fn path_seed(&self, i: usize) -> Option<u64> {
        self.slots[i].episode_seed_path
    }
}

fn reset_slot(spec: &EnvSpec, initial: Option<&Episode>, slot: &mut Slot) -> Result<(Episode, [f32; OBS])> {
    slot.rng_at_reset = slot.rng.clone();
    slot.actions.clear();
    slot.previous_action = [0.0; ACT];
    slot.steps = 0;
    slot.episode_return = 0.0;
    let episode = if let Some(e) = initial {
        slot.episode_seed_path = None;
        e.clone()
    } else {
        // A randomised start whose static shape does not converge (about 1 in 1,000 over the widest
        // currents `deepsea bench static` draws) is drawn again from the env's own stream, so one rare
        // draw cannot end a long training run; the redraws are deterministic, and a replay from
        // `rng_at_reset` repeats them. Without randomisation the failure is the config's and is returned.
        let mut attempt = 1;
        loop {
            match draw_episode(spec, slot) {
                Err(Error::Simulation(_)) if spec.randomize && attempt < MAX_RESET_DRAWS => attempt += 1,
                Err(Error::Simulation(msg)) if spec.randomize => {
                    return Err(Error::Simulation(format!("reset: {MAX_RESET_DRAWS} randomised starts in a row failed; the last: {msg}")));
                }
                other => break other?,
            }
        }
    };
    slot.previous_s_m = episode.at.s_m;
    slot.previous_deflection_deg = episode.reading.lift_deflection_deg;
    let obs = observe(spec, &episode, slot);
    Ok((episode, obs))
}

/// Randomised starts drawn at most this many times in one reset before its failure is returned.
const MAX_RESET_DRAWS: u32 = 8;

/// Draws an episode's path and conditions from the slot's stream and builds its start.
fn draw_episode(spec: &EnvSpec, slot: &mut Slot) -> Result<Episode> {
    let rng = &mut slot.rng;
    let path = match &spec.path {
        PathSource::Fixed(p) => {
            slot.episode_seed_path = None;
            p.clone()
        }
        PathSource::Random(g) => {
            let seed = rng.random::<u64>();
            slot.episode_seed_path = Some(seed);
            g.generate(seed, [0.0, 0.0])
        }
    };
    let mut config = spec.system.clone();
    let (mut lateral, mut heading_offset, mut current) = (0.0, 0.0, CurrentProfile::still());
    if spec.randomize {
        let r = &spec.env.randomize;
        config.sediment.phi_deg = draw(rng, r.sediment_phi_deg);
        config.sediment.cohesion_pa = draw(rng, r.sediment_cohesion_pa);
        config.sediment.k_phi *= draw(rng, r.sediment_k_phi_factor);
        let speed = draw(rng, r.current_speed_m_s);
        let against = rng.random_bool(0.5);
        config.ship.heave_amplitude_m = draw(rng, r.heave_amplitude_m);
        lateral = draw(rng, r.initial_cross_track_m);
        heading_offset = draw(rng, r.initial_heading_deg).to_radians();
        // Drawn after the older draws, and (`draw`) only from ranges that are not a single value, so
        // a config that pins them keeps its random stream from before they existed.
        let bottom = draw(rng, r.current_bottom_speed_m_s);
        let from_heading_deg = draw(rng, r.current_direction_deg);
        let turn_deg = draw(rng, r.current_turn_with_depth_deg);
        if speed > 0.0 || bottom > 0.0 {
            // The 50/50 `against` draw is the older along-or-against choice; a uniform direction
            // turned by 180 degrees half the time is still uniform.
            let (_, h) = path.point_at(0.0);
            let direction = (h + heading_offset).to_degrees() + from_heading_deg + if against { 180.0 } else { 0.0 };
            current = CurrentProfile::linear_in_depth(speed, bottom, direction, turn_deg, config.water.depth_m);
        }
    }
    Episode::with_offset(&config, path, current, lateral, heading_offset)
}

fn step_one(spec: &EnvSpec, e: &mut Episode, slot: &mut Slot, a: &[f32; ACT], substeps: usize) -> StepResult {
    let mut r = StepResult::default();
    slot.actions.push(*a);
    let mut clipped = [0.0f64; ACT];
    for k in 0..ACT {
        let v = a[k] as f64;
        clipped[k] = v.clamp(-1.0, 1.0);
        if clipped[k] != v {
            r.actions_clipped += 1;
        }
    }
    let max_track = spec.system.miner.drive.max_speed_m_s;
    let max_ship = spec.system.ship.max_speed_m_s;
    let residual = spec.env.residual;
    // The tracks' part of the command (residual: a correction to add), and the ship's scales along and
    // across the path.
    let (track_action, ship_scale) = match spec.action_mode {
        ActionMode::Direct => ([clipped[0] * max_track, clipped[1] * max_track], [max_ship, max_ship]),
        ActionMode::Residual => {
            let mean = 0.5 * (clipped[0] + clipped[1]) * residual.track_mean_m_s;
            let half_difference = 0.5 * (clipped[1] - clipped[0]) * residual.track_difference_m_s;
            ([mean - half_difference, mean + half_difference], [residual.ship_along_m_s, residual.ship_across_m_s])
        }
    };
    for _ in 0..substeps {
        if !e.is_running() {
            break;
        }
        let heading = e.at.heading_rad;
        let (along, across) = (clipped[2] * ship_scale[0], clipped[3] * ship_scale[1]);
        let mut ship = [along * heading.cos() - across * heading.sin(), along * heading.sin() + across * heading.cos()];
        let mut tracks = track_action;
        if spec.action_mode == ActionMode::Residual {
            let base = e.baseline_command();
            for k in 0..2 {
                let wanted = base[k] + tracks[k];
                tracks[k] = wanted.clamp(-max_track, max_track);
                r.tracks_limited |= tracks[k] != wanted;
            }
            ship = [base[2] + ship[0], base[3] + ship[1]];
        }
        let speed = ship[0].hypot(ship[1]);
        if speed > max_ship {
            ship = [ship[0] * max_ship / speed, ship[1] * max_ship / speed];
            r.ship_speed_limited = true;
        }
        if let Err(err) = e.step([tracks[0], tracks[1], ship[0], ship[1]]) {
            r.failure = Some(err.to_string());
            break;
        }
    }
    slot.steps += 1;

    // Reward terms.
    let w = &spec.env.reward;
    let cruise = spec.system.controller.cruise_speed_m_s * spec.env.control_dt_s;
    let progress = (e.at.s_m - slot.previous_s_m) / cruise;
    let cross = -(e.at.cross_track_m / 2.0).powi(2).min(10.0);
    let heading_error = e.heading_error_rad();
    let heading_term = -(heading_error / 0.2).powi(2).min(10.0);
    let x = e.reading.lift_deflection_deg / spec.system.limits.lift_deflection_max_deg;
    let deflection = -(x * x) / (1.0 - x).max(0.05);
    let f = e.system.hose_force_body_n();
    let band = &spec.env.hose_band;
    let outside = |v: f64, b: [f64; 2]| if v < b[0] { b[0] - v } else if v > b[1] { v - b[1] } else { 0.0 };
    let hose = -[(f.x, band.long_n), (f.y, band.lat_n), (f.z, band.vert_n)].iter().map(|(v, b)| (outside(*v, *b) / 5000.0).powi(2)).sum::<f64>();
    let rate = -(0..ACT).map(|k| (clipped[k] - slot.previous_action[k]).powi(2)).sum::<f64>() / 4.0;
    let broken = matches!(e.status, Status::LimitBroken | Status::Failed(_));
    let completed = e.status == Status::Completed;
    let raw = [progress, cross, heading_term, deflection, hose, rate, if broken { -1.0 } else { 0.0 }, if completed { 1.0 } else { 0.0 }];
    let weights = [w.progress, w.cross_track, w.heading, w.lift_deflection, w.hose_force, w.action_rate, w.limit, w.completion];
    for k in 0..8 {
        r.terms[k] = weights[k] * raw[k];
    }
    r.reward = r.terms.iter().sum();
    if !r.reward.is_finite() {
        // A state that blew up gives no usable reward; the failure says why.
        r.reward = -w.limit.abs();
        r.terms = [0.0; 8];
        r.terms[6] = r.reward;
    }
    slot.episode_return += r.reward;
    slot.previous_action = clipped;
    slot.previous_s_m = e.at.s_m;

    r.status = e.status.name();
    r.is_success = completed;
    r.terminated = !e.is_running() && e.status != Status::TimeCapped;
    r.truncated = !r.terminated && (slot.steps >= spec.env.max_episode_steps || e.status == Status::TimeCapped);
    r.violations = e.violations.iter().map(|v| format!("{} = {:.4} at t = {:.1} s (allowed: {})", v.limit, v.value, v.time_s, v.allowed)).collect();
    if let Status::Failed(m) = &e.status {
        r.failure = Some(m.clone());
    }
    r
}

/// The observation (README: Observation), in the path frame at the miner's projection, scaled to order
/// one. Entries that a blown-up state leaves non-finite are written as 0.
fn observe(spec: &EnvSpec, e: &Episode, slot: &mut Slot) -> [f32; OBS] {
    let s = &e.system;
    let m = &s.miner.state;
    let rotation = m.orientation.to_rotation_matrix();
    let body_velocity = rotation.inverse() * m.velocity_m_s;
    let yaw_rate = (rotation * m.angular_velocity_rad_s).z;
    let loads = s.miner.loads();
    let he = e.heading_error_rad();
    let h = e.at.heading_rad;
    let (ch, sh) = (h.cos(), h.sin());
    let to_path = |dx: f64, dy: f64| (ch * dx + sh * dy, -sh * dx + ch * dy);
    let yaw = e.yaw_unwrapped_rad;
    let (cy, sy) = (yaw.cos(), yaw.sin());
    let mut preview = [0.0; 6];
    for (k, d) in PREVIEW_M.iter().enumerate() {
        let (p, _) = e.path.point_at(e.at.s_m + d);
        let (dx, dy) = (p[0] - m.position_m.x, p[1] - m.position_m.y);
        preview[2 * k] = (cy * dx + sy * dy) / d;
        preview[2 * k + 1] = (-sy * dx + cy * dy) / d;
    }
    let buffer = s.chain.state.position_m[s.layout.buffer_index];
    let (bx, by) = to_path(m.position_m.x - buffer.x, m.position_m.y - buffer.y);
    let (hang, _) = s.ship.hang_off(s.time_s);
    let (sx, sy2) = to_path(m.position_m.x - hang.x, m.position_m.y - hang.y);
    let (vx, vy) = to_path(s.ship.velocity_m_s[0], s.ship.velocity_m_s[1]);
    let deflection = e.reading.lift_deflection_deg;
    let dt = spec.env.control_dt_s;
    let deflection_rate = (deflection - slot.previous_deflection_deg) / dt;
    slot.previous_deflection_deg = deflection;
    let f = s.hose_force_body_n();
    let values = [
        e.at.cross_track_m / 5.0,
        he.sin(),
        he.cos(),
        body_velocity.x / 0.5,
        body_velocity.y / 0.5,
        yaw_rate / 0.05,
        loads.tracks[0].slip,
        loads.tracks[1].slip,
        m.track_speed_m_s[0],
        m.track_speed_m_s[1],
        preview[0],
        preview[1],
        preview[2],
        preview[3],
        preview[4],
        preview[5],
        e.path.curvature_at(e.at.s_m) * 20.0,
        bx / 50.0,
        by / 50.0,
        sx / 50.0,
        sy2 / 50.0,
        vx,
        vy,
        deflection / 8.0,
        deflection_rate / 0.05,
        f.x / 10_000.0,
        f.y / 5_000.0,
        (f.z - 17_500.0) / 5_000.0,
        s.hose_top_tension_n() / 50_000.0,
        e.at.s_m / e.path.length_m,
    ];
    let mut out = [0.0f32; OBS];
    for (o, v) in out.iter_mut().zip(values) {
        *o = if v.is_finite() { v.clamp(-OBSERVATION_BOUND, OBSERVATION_BOUND) as f32 } else { 0.0 };
    }
    out
}
