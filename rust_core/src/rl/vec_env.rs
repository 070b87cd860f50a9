//! N environments stepped together on the system's [`WorkerPool`], one task per environment. Every
//! environment has its own ChaCha8 generator, seeded from its seed alone and advanced by its resets
//! only: env i of a vector env seeded s runs as a single env seeded s + i, bit for bit, whatever the
//! thread count.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::actions::{baseline_action, clip, quoted_or, ActionMode, Drive, Limited, ACT};
use super::config::{EnvSpec, PathSource};
use super::observation::{observe, Scales, OBS};

use super::cost::{cost, CostInputs, CostTerms};
use super::episode::{draw_episode, draw_path};
use super::reward::{reward, RewardInputs, RewardTerms};
use super::termination::StallWindow;
use crate::error::{ConfigError, Error, Result};
use crate::physics::{CurrentProfile, StaticStarts};
use crate::system::WorkerPool;
use crate::system::{Episode, Status};

/// An environment's stream, as plain numbers (for pickling): seed, stream, word position.
pub type RngState = ([u8; 32], u64, u128);

/// When an environment whose episode ended starts its next one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Autoreset {
    /// In the step that ended it, which returns the next episode's first observation and the last one
    /// beside it (SB3's `VecEnv`, Gymnasium's `SAME_STEP`).
    SameStep,
    /// In the env's next step, which ignores its action, returns the next episode's first observation
    /// with reward 0 and neither flag set (Gymnasium's default `NEXT_STEP`, which RLlib's env runners
    /// assume); the step that ended the episode returns its last observation.
    NextStep,
    /// Never: the caller resets (the single env).
    Disabled,
}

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
    /// The arc length over the last `termination.stall_time_s`.
    stall_window: StallWindow,
    previous_deflection_deg: f64,
    episode_return: f64,
    episode_seed_path: Option<u64>,
    /// Randomised starts drawn again in this episode's reset because the one before could not start,
    /// and the last one's reason ("" when none was).
    reset_redraws: u32,
    reset_redraw_reason: String,
    /// Next-step autoreset: the episode ended in the last step, the next one starts in the coming step.
    reset_pending: bool,
    /// A start given from outside (a sweep's episode), which every reset of this env returns to.
    fixed: Option<Box<Episode>>,
    /// The static shapes this env's resets solved, which the next resets reuse when their start is the
    /// same one turned (a new lane pattern in still water).
    static_starts: StaticStarts,
}

/// Where an environment's episode stands (the progress keys of the env's info).
#[derive(Debug, Clone, Default)]
pub struct Progress {
    pub time_s: f64,
    pub path_s_m: f64,
    pub path_length_m: f64,
    /// The path's name.
    pub path: String,
    pub cross_track_m: f64,
    pub lift_deflection_deg: f64,
    pub status: &'static str,
    /// The hose force on the miner in its body frame (long, lat, vert), N.
    pub hose_force_body_n: [f64; 3],
    /// The seed of a drawn path (None for a fixed one).
    pub path_seed: Option<u64>,
    /// Randomised starts drawn again at this episode's reset (their static shape was not found), and the
    /// last failed one's reason ("" when none was). After `MAX_RESET_DRAWS` the episode starts from the
    /// config's own (unrandomised) system instead and the reason says so.
    pub reset_redraws: u32,
    pub reset_redraw_reason: String,
}

fn progress(e: &Episode, slot: &Slot) -> Progress {
    let f = e.system.hose_force_body_n();
    Progress {
        time_s: e.system.elapsed_s(),
        path_s_m: e.at.s_m,
        path_length_m: e.path.length_m,
        path: e.path.name.clone(),
        cross_track_m: e.at.cross_track_m,
        lift_deflection_deg: e.reading.lift_deflection_deg,
        status: e.status.name(),
        hose_force_body_n: [f.x, f.y, f.z],
        path_seed: slot.episode_seed_path,
        reset_redraws: slot.reset_redraws,
        reset_redraw_reason: slot.reset_redraw_reason.clone(),
    }
}

/// What one environment's step produced.
#[derive(Debug, Clone, Default)]
pub struct StepResult {
    pub reward: f64,
    pub terms: RewardTerms,
    /// The constraint cost (the number of constraints the step's end state breaks) and its terms.
    pub cost: f64,
    pub cost_terms: CostTerms,
    pub terminated: bool,
    pub truncated: bool,
    pub is_success: bool,
    /// Action components outside [-1, 1] that were clipped this step.
    pub actions_clipped: u32,
    /// The ship's asked speed was above its limit and was scaled down.
    pub ship_speed_limited: bool,
    /// A residual command asked a track for more than its top speed and was held to it.
    pub tracks_limited: bool,
    /// The episode at the end of the step, before any autoreset.
    pub progress: Progress,
    /// When the episode ended: its observation before any autoreset, its return and length.
    pub final_observation: Option<[f32; OBS]>,
    pub episode_return: f64,
    pub episode_length: u32,
    /// Limit violations and a simulation failure, as text.
    pub violations: Vec<String>,
    pub failure: Option<String>,
    /// The autoreset after the episode ended could not build the next episode.
    pub reset_error: Option<String>,
    /// Next-step autoreset: this step started the env's next episode instead of stepping it (its action
    /// was not used; reward 0, neither flag, `progress` the new episode's).
    pub reset_step: bool,
}

/// What every environment's step and reset read.
struct Shared {
    spec: EnvSpec,
    scales: Scales,
    /// The initial episode when nothing is drawn per episode (fixed path, no randomisation): a reset is
    /// then a copy instead of a static solve.
    initial: Option<Episode>,
    substeps: usize,
}

pub struct VecEnvCore {
    pub episodes: Vec<Episode>,
    slots: Vec<Slot>,
    pub observations: Vec<[f32; OBS]>,
    pool: WorkerPool,
    shared: Shared,
    pub autoreset: Autoreset,
}

/// An env's generator for `seed`. The seed alone decides it (not the env's index), so a vector env's env
/// i seeded s + i draws the paths and conditions of a single env seeded s + i (Gymnasium's convention).
/// Envs seeded apart never share draws; envs given the same seed run the same episodes, as they should.
fn env_stream(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

impl VecEnvCore {
    /// `num_envs` environments on `threads` worker threads (both at least 1: [`crate::io::env`] checks
    /// them for the bindings), env i reset from seed + i (from i when None).
    pub fn new(
        spec: EnvSpec,
        num_envs: usize,
        threads: usize,
        autoreset: Autoreset,
        seed: Option<u64>,
    ) -> Result<Self> {
        let substeps = (spec.env.control_dt_s / spec.system.solver.pipe_dt_s).round().max(1.0) as usize;
        let initial = match (&spec.path, spec.randomize) {
            (PathSource::Fixed(p), false) => Some(Episode::new(&spec.system, p.clone(), CurrentProfile::still())?),
            _ => None,
        };
        let slots = (0..num_envs)
            .map(|i| {
                // Env i starts from seed + i (from i without a seed), as a first reset(seed) would restart it.
                let rng = env_stream(seed.unwrap_or(0).wrapping_add(i as u64));
                Slot {
                    rng_at_reset: rng.clone(),
                    rng,
                    actions: Vec::new(),
                    previous_action: [0.0; ACT],
                    steps: 0,
                    previous_s_m: 0.0,
                    stall_window: StallWindow::default(),
                    previous_deflection_deg: 0.0,
                    episode_return: 0.0,
                    episode_seed_path: None,
                    reset_redraws: 0,
                    reset_redraw_reason: String::new(),
                    reset_pending: false,
                    fixed: None,
                    static_starts: StaticStarts::default(),
                }
            })
            .collect();
        let shared = Shared { scales: Scales::new(&spec), spec, initial, substeps };
        let mut core = VecEnvCore {
            episodes: Vec::new(),
            slots,
            observations: vec![[0.0; OBS]; num_envs],
            pool: WorkerPool::new(threads)?,
            shared,
            autoreset,
        };
        // A fixed (unrandomised) system that cannot start is the config's fault: the error names the env
        // and the inputs (the static solve's message). A randomised one redraws (reset_slot).
        core.reset_all(None)?;
        Ok(core)
    }

    /// Gives env i the start `starts[i]` (a sweep's episode, built by the caller): every reset returns
    /// to it, and all are reset now. Such envs do not pickle: a record replays from the env's stream,
    /// which does not hold the start ([`VecEnvCore::has_fixed_starts`]).
    pub fn set_starts(&mut self, starts: Vec<Episode>) -> Result<()> {
        if starts.len() != self.num_envs() {
            return Err(ConfigError::single(
                "<set_starts>",
                "starts",
                starts.len().to_string(),
                format!("must give one start per env ({})", self.num_envs()),
            )
            .into());
        }
        for (slot, start) in self.slots.iter_mut().zip(starts) {
            slot.fixed = Some(Box::new(start));
        }
        self.reset_all(None)
    }

    pub fn has_fixed_starts(&self) -> bool {
        self.slots.iter().any(|s| s.fixed.is_some())
    }

    pub fn spec(&self) -> &EnvSpec {
        &self.shared.spec
    }

    /// Truncates episodes at `steps` from now on (the running ones too): the cap `gym.make`'s TimeLimit
    /// holds, so the two agree ([`crate::io::env::episode_step_cap`] checks it for the bindings).
    pub fn set_max_episode_steps(&mut self, steps: u32) {
        self.shared.spec.env.max_episode_steps = steps.max(1);
    }

    pub fn num_envs(&self) -> usize {
        self.slots.len()
    }

    /// The entries of this env's observation: the first this many of every [`OBS`]-long observation.
    pub fn observation_len(&self) -> usize {
        self.shared.spec.observation_len()
    }

    pub fn threads(&self) -> usize {
        self.pool.threads()
    }

    /// Resets every environment; `seeds[i]` (if given) restarts env i's stream from that seed.
    pub fn reset_all(&mut self, seeds: Option<&[u64]>) -> Result<()> {
        if let Some(s) = seeds {
            if s.len() != self.num_envs() {
                return Err(ConfigError::single(
                    "<reset>",
                    "seed",
                    format!("{} seeds", s.len()),
                    format!("must give one seed per env ({})", self.num_envs()),
                )
                .into());
            }
        }
        for (i, slot) in self.slots.iter_mut().enumerate() {
            if let Some(s) = seeds {
                slot.rng = env_stream(s[i]);
            }
        }
        let shared = &self.shared;
        let built = self.pool.map(self.slots.iter_mut().collect(), |slot| reset_slot(shared, slot))?;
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
            slot.rng = env_stream(s);
        }
        let (e, obs) = reset_slot(&self.shared, slot)?;
        self.episodes[i] = e;
        self.observations[i] = obs;
        Ok(())
    }

    /// One control step of every env with `actions` (num_envs × 4, each in [-1, 1]; outside is clipped
    /// and counted, NaN or infinite is refused before anything moves).
    pub fn step(&mut self, actions: &[f32]) -> Result<Vec<StepResult>> {
        let n = self.num_envs();
        if actions.len() != n * ACT {
            return Err(ConfigError::single(
                "<step>",
                "actions",
                format!("{} values", actions.len()),
                format!("must be num_envs x 4 = {} values", n * ACT),
            )
            .into());
        }
        if let Some(k) = actions.iter().position(|a| !a.is_finite()) {
            return Err(ConfigError::single(
                "<step>",
                format!("actions[{}][{}]", k / ACT, k % ACT),
                actions[k].to_string(),
                "must be a finite number (the action box is [-1, 1])",
            )
            .into());
        }
        let shared = &self.shared;
        let autoreset = self.autoreset;
        let items: Vec<_> = self
            .episodes
            .iter_mut()
            .zip(self.slots.iter_mut())
            .zip(self.observations.iter_mut().zip(actions.chunks(ACT)))
            .collect();
        let results = self.pool.map(items, |((e, slot), (obs, a))| {
            if slot.reset_pending {
                let mut r = StepResult { reset_step: true, ..StepResult::default() };
                match reset_slot(shared, slot) {
                    Ok((fresh, o)) => {
                        *e = fresh;
                        *obs = o;
                    }
                    Err(err) => r.reset_error = Some(err.to_string()),
                }
                r.progress = progress(e, slot);
                return r;
            }
            let a: [f32; ACT] = [a[0], a[1], a[2], a[3]];
            let mut r = step_one(shared, e, slot, &a);
            *obs = observe(&shared.spec, &shared.scales, e, &mut slot.previous_deflection_deg);
            r.progress = progress(e, slot);
            if r.terminated || r.truncated {
                r.final_observation = Some(*obs);
                r.episode_return = slot.episode_return;
                r.episode_length = slot.steps;
                match autoreset {
                    Autoreset::SameStep => match reset_slot(shared, slot) {
                        Ok((fresh, o)) => {
                            *e = fresh;
                            *obs = o;
                        }
                        Err(err) => r.reset_error = Some(err.to_string()),
                    },
                    Autoreset::NextStep => slot.reset_pending = true,
                    Autoreset::Disabled => {}
                }
            }
            r
        })?;
        if let Some((i, msg)) = results.iter().enumerate().find_map(|(i, r)| r.reset_error.as_ref().map(|m| (i, m))) {
            return Err(Error::Simulation(format!("env {i}: autoreset: {msg}")));
        }
        Ok(results)
    }

    /// Where env i's episode stands now.
    pub fn progress(&self, i: usize) -> Progress {
        progress(&self.episodes[i], &self.slots[i])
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
        let shared = &self.shared;
        let (e, slot) = (&mut self.episodes[i], &mut self.slots[i]);
        for a in actions {
            let r = step_one(shared, e, slot, a);
            self.observations[i] = observe(&shared.spec, &shared.scales, e, &mut slot.previous_deflection_deg);
            if r.terminated || r.truncated {
                // Recorded after its last step, a next-step env still has its reset to come.
                slot.reset_pending = self.autoreset == Autoreset::NextStep;
                break;
            }
        }
        Ok(())
    }

    /// Every env's [`baseline_action`] now (what the baseline would do from the state the last observation
    /// shows), or an error naming the action modes that have one.
    pub fn baseline_actions(&self) -> Result<Vec<[f32; ACT]>> {
        let mode = self.shared.spec.action_mode;
        self.episodes
            .iter()
            .map(|e| {
                baseline_action(mode, e).map(|a| a.map(|v| v as f32)).ok_or_else(|| {
                    let with_one = ActionMode::NAMED.iter().filter(|(_, m)| m.has_baseline_action());
                    ConfigError::single(
                        "<env kwargs>",
                        "action_mode",
                        format!("\"{}\"", mode.name()),
                        format!(
                            "has no action equal to the baseline's; the modes with one: {}",
                            quoted_or(with_one.map(|(n, _)| *n))
                        ),
                    )
                    .into()
                })
            })
            .collect()
    }

    /// How many static shapes env `i` keeps for its resets to reuse.
    pub fn static_shapes_kept(&self, i: usize) -> usize {
        self.slots[i].static_starts.len()
    }

    pub fn path_seed(&self, i: usize) -> Option<u64> {
        self.slots[i].episode_seed_path
    }
}

/// Randomised starts drawn at most this many times in one reset before its failure is returned.
const MAX_RESET_DRAWS: u32 = 8;

fn reset_slot(shared: &Shared, slot: &mut Slot) -> Result<(Episode, [f32; OBS])> {
    let spec = &shared.spec;
    slot.rng_at_reset = slot.rng.clone();
    slot.reset_pending = false;
    slot.actions.clear();
    slot.previous_action = [0.0; ACT];
    slot.steps = 0;
    slot.episode_return = 0.0;
    // A given start (a sweep's), else the env's one fixed start, else a draw.
    let given = slot.fixed.as_deref().or(shared.initial.as_ref()).cloned();
    let episode = if let Some(e) = given {
        slot.episode_seed_path = None;
        e
    } else {
        // A randomised start whose static shape does not converge (about 1 in 1,000 over the widest
        // currents `deepsea bench static` draws) is drawn again from the env's own stream, so one rare
        // draw cannot end a long training run; the redraws are deterministic, and a replay from
        // `rng_at_reset` repeats them. Without randomisation the failure is the config's and is returned.
        slot.reset_redraws = 0;
        slot.reset_redraw_reason.clear();
        loop {
            match draw_episode(spec, &mut slot.rng, &mut slot.static_starts) {
                Err(Error::Simulation(msg)) if spec.randomize && slot.reset_redraws + 1 < MAX_RESET_DRAWS => {
                    slot.reset_redraws += 1;
                    slot.reset_redraw_reason = msg;
                }
                Err(Error::Simulation(msg)) if spec.randomize => {
                    // Out of draws: the env starts from the config's own system on a path of the stream, so
                    // one env's bad luck never fails its neighbours' step; the info says so.
                    slot.reset_redraws += 1;
                    slot.reset_redraw_reason =
                        format!("{MAX_RESET_DRAWS} randomised starts failed, started unrandomised; the last: {msg}");
                    let (path, path_seed) = draw_path(spec, &mut slot.rng);
                    slot.episode_seed_path = path_seed;
                    break Episode::with_offset_reusing(
                        &spec.system,
                        path,
                        CurrentProfile::still(),
                        0.0,
                        0.0,
                        &mut slot.static_starts,
                    )?;
                }
                other => {
                    let (e, path_seed) = other?;
                    slot.episode_seed_path = path_seed;
                    break e;
                }
            }
        }
    };
    slot.previous_s_m = episode.at.s_m;
    slot.stall_window.reset(episode.system.elapsed_s(), episode.at.s_m);
    slot.previous_deflection_deg = episode.reading.lift_deflection_deg;
    let obs = observe(spec, &shared.scales, &episode, &mut slot.previous_deflection_deg);
    Ok((episode, obs))
}

fn step_one(shared: &Shared, e: &mut Episode, slot: &mut Slot, a: &[f32; ACT]) -> StepResult {
    let spec = &shared.spec;
    let mut r = StepResult::default();
    slot.actions.push(*a);
    let (clipped, outside) = clip(a);
    r.actions_clipped = outside;
    let drive = Drive::new(spec.action_mode, &spec.env.residual, &spec.system, &clipped);
    let mut limited = Limited::default();
    for _ in 0..shared.substeps {
        if !e.is_running() {
            break;
        }
        let command = drive.command(e, &mut limited);
        if let Err(err) = e.step(command) {
            r.failure = Some(err.to_string());
            break;
        }
    }
    r.ship_speed_limited = limited.ship_speed;
    r.tracks_limited = limited.tracks;
    slot.steps += 1;
    // The env's own endings (configs/env/mining.toml [termination]) end a running episode as a broken
    // limit does, after the system's own checks of the step.
    if e.is_running() {
        if let Some(v) =
            slot.stall_window.check(&spec.env.termination, e.system.elapsed_s(), e.at.s_m, e.at.cross_track_m)
        {
            e.violations.push(v);
            e.status = Status::LimitBroken;
        }
    }

    let completed = e.status == Status::Completed;
    let hose = {
        let f = e.system.hose_force_body_n();
        [f.x, f.y, f.z]
    };
    let (total, terms) = reward(
        &spec.env.reward,
        &spec.env.hose_band,
        spec.env.task.penalty_cap,
        &RewardInputs {
            progress_m: e.at.s_m - slot.previous_s_m,
            cruise_step_m: spec.system.controller.cruise_speed_m_s * spec.env.control_dt_s,
            cross_track_m: e.at.cross_track_m,
            heading_error_rad: e.heading_error_rad(),
            lift_deflection_deg: e.reading.lift_deflection_deg,
            lift_deflection_max_deg: spec.system.limits.lift_deflection_max_deg,
            hose_force_body_n: hose,
            action_change_sq: (0..ACT).map(|k| (clipped[k] - slot.previous_action[k]).powi(2)).sum::<f64>(),
            limit_broken: matches!(e.status, Status::LimitBroken | Status::Failed(_)),
            completed,
        },
    );
    r.reward = total;
    r.terms = terms;
    r.cost_terms = cost(
        &spec.env.cost,
        &CostInputs {
            lift_deflection_deg: e.reading.lift_deflection_deg,
            lift_deflection_max_deg: spec.system.limits.lift_deflection_max_deg,
            hose_force_body_n: hose,
            buffer_clearance_m: e.reading.buffer_clearance_m,
        },
    );
    r.cost = r.cost_terms.total();
    slot.episode_return += r.reward;
    slot.previous_action = clipped;
    slot.previous_s_m = e.at.s_m;

    r.is_success = completed;
    r.terminated = !e.is_running() && e.status != Status::TimeCapped;
    r.truncated = !r.terminated && (slot.steps >= spec.env.max_episode_steps || e.status == Status::TimeCapped);
    r.violations = e
        .violations
        .iter()
        .map(|v| format!("{} = {:.4} at t = {:.1} s (allowed: {})", v.limit, v.value, v.time_s, v.allowed))
        .collect();
    if let Status::Failed(m) = &e.status {
        r.failure = Some(m.clone());
    }
    r
}
