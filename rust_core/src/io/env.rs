//! The RL environment's inputs, from loose values to typed ones, each checked once here: the env config
//! file with its sections given as tables (`reward`, `randomize`, `residual`, `hose_band`, `cost`,
//! `termination`, `task`), the path names, and the env's arguments (num_envs, threads, control_dt_s,
//! max_episode_steps, action_mode, seeds). [`ENV_ARGUMENTS`] declares every keyword argument of the env and
//! the vector envs once; the bindings convert Python values into [`EnvArgs`] and check nothing this module
//! checks.

use std::path::{Path, PathBuf};

use crate::error::{ConfigError, Problem, Result};
use crate::io::toml::{deserialize, deserialize_collecting, read_table};
use crate::io::{load_system, system_file, working_dir, Override};
use crate::rl::{quoted_or, ActionMode, EnvConfig, EnvSpec, PathSource, VecEnvCore, MAX_EPISODE_STEPS_ALLOWED};
use crate::system::{LaneGeneratorSpec, MiningPath};

/// Where argument errors say they come from.
const ARGS: &str = "<env kwargs>";

/// The path names every path argument takes.
const PATH_NAMES: &str = "I, II, mode_I, mode_II, random";

/// The file stem in `configs/paths/` a path name means (`I`, `mode_I`, `1` -> `mode_I`, ...), None for
/// anything else (a path file).
pub fn path_name(choice: &str) -> Option<&'static str> {
    match choice {
        "I" | "mode_I" | "1" => Some("mode_I"),
        "II" | "mode_II" | "2" => Some("mode_II"),
        "random" => Some("random"),
        _ => None,
    }
}

/// A path by name: `I`/`mode_I`, `II`/`mode_II`, `random` (the generator's pattern for `seed`), or a
/// path file. `deepsea evaluate` and the env both take their paths from here.
pub fn resolve_path(
    choice: &str,
    seed: u64,
    config_dir: Option<&Path>,
) -> std::result::Result<MiningPath, ConfigError> {
    let Some(name) = path_name(choice) else {
        let p = Path::new(choice);
        if !p.is_file() {
            return Err(ConfigError::single(
                "<arguments>",
                "path",
                format!("\"{choice}\""),
                format!("must be {PATH_NAMES}, or a path file that exists"),
            ));
        }
        return MiningPath::from_file(p);
    };
    let dir = config_dir.ok_or_else(|| {
        ConfigError::single(
            "<arguments>",
            "path",
            format!("\"{choice}\""),
            "cannot find a configs/ folder for the named paths; set DEEPSEA_CONFIG_DIR or give a path file",
        )
    })?;
    let file = dir.join("paths").join(format!("{name}.toml"));
    if name == "random" {
        Ok(LaneGeneratorSpec::from_file(&file)?.generate(seed, [0.0, 0.0]))
    } else {
        MiningPath::from_file(&file)
    }
}

/// The env's path argument: as [`resolve_path`], except that `random` is a new pattern every episode
/// (drawn from the env's stream), `random:N` the generator's pattern for seed N, every episode, and a lane
/// generator's file (a `[random]` table of ranges) a new pattern from its ranges every episode. A bare
/// name that is a file of `configs/paths/` (`random_short_lanes`) means that file.
pub fn path_source(choice: &str, config_dir: Option<&Path>) -> std::result::Result<PathSource, ConfigError> {
    if choice == "random" {
        let dir = config_dir.ok_or_else(|| {
            ConfigError::single(
                ARGS,
                "path",
                "\"random\"",
                "cannot find configs/paths/random.toml; set DEEPSEA_CONFIG_DIR",
            )
        })?;
        return Ok(PathSource::Random(LaneGeneratorSpec::from_file(&dir.join("paths").join("random.toml"))?));
    }
    // A bare name of a file in configs/paths/ (random_short_lanes) is that file.
    let named = config_dir
        .map(|d| d.join("paths").join(format!("{choice}.toml")))
        .filter(|f| path_name(choice).is_none() && !choice.contains(['/', '.']) && f.is_file());
    let file = named.as_deref().unwrap_or(Path::new(choice));
    if file.is_file() && read_table(file, "path").is_ok_and(|t| t.contains_key("random")) {
        // A lane generator's file (a [random] table, as configs/paths/random.toml): a new pattern from its
        // ranges every episode, e.g. short lanes for a curriculum of turns.
        return Ok(PathSource::Random(LaneGeneratorSpec::from_file(file)?));
    }
    if let Some(seed) = choice.strip_prefix("random:") {
        let seed: u64 = seed.parse().map_err(|_| {
            ConfigError::single(ARGS, "path", format!("\"{choice}\""), "random:N needs an integer seed N >= 0")
        })?;
        return Ok(PathSource::Fixed(resolve_path("random", seed, config_dir)?));
    }
    let choice = named.as_deref().and_then(Path::to_str).unwrap_or(choice);
    resolve_path(choice, 0, config_dir).map(PathSource::Fixed).map_err(|e| {
        if e.problems.first().is_some_and(|p| p.key == "path" && p.allowed.starts_with("must be")) {
            ConfigError::single(ARGS, "path", format!("\"{choice}\""), format!("must be {PATH_NAMES}, random:N (the lane generator's pattern for seed N, every episode), a path file or a lane generator's file that exists"))
        } else {
            e
        }
    })
}

/// Reads the env config at `path`, then applies `sections` (`reward`, `randomize`, `residual`,
/// `hose_band`, `cost`, `termination`, `task`: tables of names to values) and the top-level values `control_dt_s` and
/// `max_episode_steps` when given, and checks the result.
pub fn load_env_config(
    path: &Path,
    sections: &[(&str, Option<&LooseTable>)],
    control_dt_s: Option<f64>,
    max_episode_steps: Option<i64>,
) -> std::result::Result<EnvConfig, ConfigError> {
    let source = path.display().to_string();
    let mut table = read_table(path, "env config")?;
    // Every argument's problem at once: names a section does not have and values of no TOML type.
    let mut argument_problems = Vec::new();
    for &(section, given) in sections {
        let Some(given) = given else { continue };
        let Some(toml::Value::Table(target)) = table.get_mut(section) else {
            return Err(ConfigError::single(&source, section, "", "is missing"));
        };
        let mut known: Vec<String> = target.keys().cloned().collect();
        if section == "randomize" {
            known.extend(
                crate::rl::OPTIONAL_RANDOMIZE_KEYS.iter().filter(|k| !target.contains_key(**k)).map(|k| k.to_string()),
            );
        }
        known.sort();
        for (name, value) in given {
            if !known.contains(name) {
                argument_problems.push(Problem {
                    key: format!("{section}[\"{name}\"]"),
                    value: value.to_string(),
                    allowed: format!("is not a {section} name; known: {}", known.join(", ")),
                });
                continue;
            }
            let v: toml::Value = match serde_json::from_value(value.clone()) {
                Ok(v) => v,
                Err(e) => {
                    argument_problems.push(Problem {
                        key: format!("{section}[\"{name}\"]"),
                        value: value.to_string(),
                        allowed: e.to_string(),
                    });
                    continue;
                }
            };
            let v = match v {
                toml::Value::Integer(i) => toml::Value::Float(i as f64),
                toml::Value::Array(a) => toml::Value::Array(
                    a.into_iter()
                        .map(|x| if let toml::Value::Integer(i) = x { toml::Value::Float(i as f64) } else { x })
                        .collect(),
                ),
                other => other,
            };
            target.insert(name.clone(), v);
        }
    }
    // The arguments replace the file's values and are checked by the same rules; a problem is named under
    // the arguments when the arguments set that value (a `randomize` range given as a keyword is the
    // caller's, not the file's), a type error at deserialisation as a range error at validation.
    let mut given: Vec<String> =
        sections.iter().filter(|(_, given)| given.is_some()).map(|(name, _)| format!("{name}.")).collect();
    given.extend(control_dt_s.map(|_| "control_dt_s".to_string()));
    given.extend(max_episode_steps.map(|_| "max_episode_steps".to_string()));
    // Problems all with values the arguments set (or with the arguments themselves) are named under them.
    let source_of = |problems: &[Problem]| {
        let by_arguments = problems.iter().all(|p| {
            p.key.contains("[\"")
                || given.iter().any(|g| p.key == *g || (g.ends_with('.') && p.key.starts_with(g.as_str())))
        });
        if by_arguments {
            ARGS.to_string()
        } else {
            source.clone()
        }
    };
    let (config, mut problems) = deserialize_collecting::<EnvConfig>(toml::Value::Table(table), &source);
    // serde names the key, not the value: the one given.
    for p in &mut problems {
        let value = p
            .key
            .split_once('.')
            .and_then(|(section, name)| sections.iter().find(|(s, _)| *s == section)?.1?.get(name));
        if let (true, Some(v)) = (p.value.is_empty(), value) {
            p.value = v.to_string();
        }
    }
    let Some(mut config) = config else {
        problems.splice(0..0, argument_problems);
        return Err(ConfigError { source_name: source_of(&problems), problems });
    };
    if !config.cost.penalize_in_reward {
        // The weights in force: what env_config() and the env's reward_weights then show.
        config.reward.lift_deflection = 0.0;
        config.reward.hose_force = 0.0;
    }
    if let Some(dt) = control_dt_s {
        config.control_dt_s = dt;
    }
    if let Some(m) = max_episode_steps {
        config.max_episode_steps = episode_step_cap(m)?;
    }
    problems.extend(config.validate());
    problems.splice(0..0, argument_problems);
    if !problems.is_empty() {
        return Err(ConfigError { source_name: source_of(&problems), problems });
    }
    Ok(config)
}

/// An action mode by name.
pub fn action_mode(name: &str) -> std::result::Result<ActionMode, ConfigError> {
    ActionMode::NAMED.iter().find(|(n, _)| *n == name).map(|(_, m)| *m).ok_or_else(|| {
        ConfigError::single(
            ARGS,
            "action_mode",
            format!("\"{name}\""),
            format!("must be {}", quoted_or(ActionMode::NAMED.iter().map(|(n, _)| *n))),
        )
    })
}

/// The `autoreset_mode` argument: when an env whose episode ended starts the next ([`Autoreset`]).
pub fn autoreset_mode(name: &str) -> std::result::Result<crate::rl::Autoreset, ConfigError> {
    use crate::rl::Autoreset;
    match name {
        "same_step" => Ok(Autoreset::SameStep),
        "next_step" => Ok(Autoreset::NextStep),
        "disabled" => Ok(Autoreset::Disabled),
        other => Err(ConfigError::single(
            ARGS,
            "autoreset_mode",
            format!("\"{other}\""),
            "must be \"same_step\", \"next_step\" or \"disabled\"",
        )),
    }
}

/// The most envs one vector env holds: each is a whole coupled system (~0.3 MB with its matrices), and
/// more than this on one machine is a typo (2**40 envs would ask for 800 TB and abort the process).
pub const MAX_ENVS: usize = 65_536;
/// The most worker threads of a vector env's pool.
pub const MAX_THREADS: usize = 1_024;

/// The `max_episode_steps` argument (of the env, or the one `gym.make` gives its TimeLimit): 1 to u32's
/// largest.
pub fn episode_step_cap(value: i64) -> std::result::Result<u32, ConfigError> {
    match u32::try_from(value) {
        Ok(n) if n >= 1 => Ok(n),
        _ => Err(ConfigError::single(ARGS, "max_episode_steps", value.to_string(), MAX_EPISODE_STEPS_ALLOWED)),
    }
}

/// A count argument `name` from 1 to `most` (`MAX_ENVS` for num_envs, `MAX_THREADS` for threads).
pub fn count(name: &str, value: i64, most: usize) -> std::result::Result<usize, ConfigError> {
    match usize::try_from(value) {
        Ok(n) if (1..=most).contains(&n) => Ok(n),
        _ => Err(ConfigError::single(ARGS, name, value.to_string(), format!("must be an integer from 1 to {most}"))),
    }
}

/// Seed arguments of a reset: integers >= 0 (`name` is the argument, e.g. `seed`).
pub fn seeds(name: &str, values: &[i64]) -> std::result::Result<Vec<u64>, ConfigError> {
    values.iter().map(|&v| seed_in("<reset>", name, v)).collect()
}

/// A seed argument of a command (evaluate's random path, bench static's draws): an integer >= 0.
pub fn seed(name: &str, value: i64) -> std::result::Result<u64, ConfigError> {
    seed_in("<arguments>", name, value)
}

/// The one seed rule: an integer >= 0, refused under `source` and `name`.
fn seed_in(source: &str, name: &str, value: i64) -> std::result::Result<u64, ConfigError> {
    u64::try_from(value).map_err(|_| ConfigError::single(source, name, value.to_string(), "must be an integer >= 0"))
}

/// A table argument as it crosses from Python: names to plain values (numbers, strings, booleans, lists,
/// tables), not yet checked.
pub type LooseTable = serde_json::Map<String, serde_json::Value>;

/// The fronts that take an argument: the single env, SB3's vector env, Gymnasium's vector env.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Front {
    /// `DeepSeaMiningEnv` (and `gymnasium.make`).
    Env,
    /// `DeepSeaMiningVecEnv`, SB3's `VecEnv`.
    VecEnv,
    /// `DeepSeaMiningVectorEnv` (`gymnasium.make_vec`).
    VectorEnv,
}

/// An argument's default, as Python writes it.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
#[serde(untagged)]
pub enum ArgumentDefault {
    /// `None`: the meaning says what it stands for (most often the env config's or the system's value).
    None,
    Bool(bool),
    Int(i64),
    Str(&'static str),
}

/// One keyword argument of the env and the vector envs.
#[derive(Debug, Clone, serde::Serialize)]
pub struct EnvArgument {
    pub name: &'static str,
    /// The annotation the Python signatures write.
    pub python_type: &'static str,
    pub default: ArgumentDefault,
    pub fronts: &'static [Front],
    /// The core takes it (`render_mode` is the Python fronts' own).
    pub core: bool,
    pub meaning: &'static str,
}

pub const DEFAULT_PATH: &str = "mode_I";
pub const DEFAULT_SYSTEM: &str = "paper";
pub const DEFAULT_ACTION_MODE: &str = "direct";
pub const DEFAULT_AUTORESET_MODE: &str = "same_step";
pub const DEFAULT_NUM_ENVS: i64 = 1;
/// The most threads a vector env takes by default: the machine's cores, at most this many.
pub const DEFAULT_THREADS_MAX: usize = 2;

const EVERY: &[Front] = &[Front::Env, Front::VecEnv, Front::VectorEnv];
const VECTORS: &[Front] = &[Front::VecEnv, Front::VectorEnv];

const fn arg(
    name: &'static str,
    python_type: &'static str,
    default: ArgumentDefault,
    fronts: &'static [Front],
    meaning: &'static str,
) -> EnvArgument {
    EnvArgument { name, python_type, default, fronts, core: true, meaning }
}

/// Every keyword argument of the env and the vector envs, in the single env's order (the vector envs'
/// own first): the one declaration of each. The Python signatures, the bindings' and the stub's are
/// checked against it (tests/test_env_arguments.py); the env's docstring and the docs' table are made
/// from it.
pub const ENV_ARGUMENTS: &[EnvArgument] = &[
    arg("num_envs", "int", ArgumentDefault::Int(DEFAULT_NUM_ENVS), VECTORS, "how many envs the batch steps"),
    arg(
        "seed",
        "int | None",
        ArgumentDefault::None,
        &[Front::VecEnv],
        "the seed env i starts from is seed + i (None: each env's own stream 0); Gymnasium's vector env and the \
         single env take theirs at reset",
    ),
    arg(
        "threads",
        "int | None",
        ArgumentDefault::None,
        VECTORS,
        "worker threads stepping the batch (None: the machine's cores, at most 2); the trajectories are the \
         same bits for any count",
    ),
    arg(
        "autoreset_mode",
        "str | AutoresetMode",
        ArgumentDefault::Str(DEFAULT_AUTORESET_MODE),
        &[Front::VectorEnv],
        "\"same_step\" or \"next_step\" (Gymnasium's AutoresetMode too); SB3's vector env always resets in the \
         same step",
    ),
    arg(
        "path",
        "str | os.PathLike",
        ArgumentDefault::Str(DEFAULT_PATH),
        EVERY,
        "\"mode_I\", \"mode_II\", \"random\" (a new seeded lane pattern every episode), \"random:N\" (the pattern of \
         seed N every episode), a path file, or a lane generator's file (a [random] table of ranges, as \
         configs/paths/random.toml: a new pattern from its ranges every episode); a bare name of a file in \
         configs/paths/ means that file (\"random_short_lanes\": lanes of 60-120 m, a curriculum of turns)",
    ),
    arg(
        "system",
        "str | os.PathLike",
        ArgumentDefault::Str(DEFAULT_SYSTEM),
        EVERY,
        "a system config's name in configs/system/, or a file",
    ),
    arg(
        "overrides",
        "Mapping[str, Any] | None",
        ArgumentDefault::None,
        EVERY,
        "system values by dotted key (\"soil.cohesion_pa\": 3000.0), over the system config",
    ),
    arg(
        "control_dt_s",
        "float | None",
        ArgumentDefault::None,
        EVERY,
        "simulated seconds per step, a whole number of pipeline steps (solver.pipe_dt_s), refused otherwise, \
         not rounded (None: the env config's)",
    ),
    arg(
        "randomize",
        "bool | Mapping[str, Any]",
        ArgumentDefault::Bool(false),
        EVERY,
        "True draws each episode's sediment, sea state and start from the env config's [randomize] ranges; a \
         dict of ranges by name replaces those ranges (and turns it on)",
    ),
    arg(
        "reward",
        "Mapping[str, float] | None",
        ArgumentDefault::None,
        EVERY,
        "reward weights by term name, over the env config's [reward]",
    ),
    EnvArgument {
        core: false,
        ..arg(
            "render_mode",
            "str | None",
            ArgumentDefault::None,
            EVERY,
            "\"rgb_array\" (or \"human\" for the single env): the frames of render()",
        )
    },
    arg(
        "config_dir",
        "str | os.PathLike | None",
        ArgumentDefault::None,
        EVERY,
        "the configs/ folder the names resolve in (None: $DEEPSEA_CONFIG_DIR, else found upward from the \
         working directory, else the packaged defaults)",
    ),
    arg(
        "max_episode_steps",
        "int | None",
        ArgumentDefault::None,
        EVERY,
        "the step cap (None: the env config's; a registered id's own, through Gymnasium's TimeLimit)",
    ),
    arg(
        "action_mode",
        "str",
        ArgumentDefault::Str(DEFAULT_ACTION_MODE),
        EVERY,
        "\"direct\" (the two track speeds and the ship's velocity), \"residual\" (corrections to the baseline \
         controller's command), \"steer\" (the tracks' mean speed and a turn demand through the baseline's relay), \
         \"yaw_rate\" (their mean speed and a yaw-rate demand held by an inner loop) or \"heading\" (their mean \
         speed and a heading off the path's, held by the baseline's heading relay); see Actions",
    ),
    arg(
        "residual",
        "Mapping[str, float] | None",
        ArgumentDefault::None,
        EVERY,
        "the residual and yaw-rate actions' scales by name (track_mean_m_s, track_difference_m_s, \
         ship_along_m_s, ship_across_m_s), over the env config's [residual]",
    ),
    arg(
        "hose_band",
        "Mapping[str, Any] | None",
        ArgumentDefault::None,
        EVERY,
        "the hose force's band that the reward does not penalise, by component (long_n, lat_n, vert_n: [low, high])",
    ),
    arg(
        "cost",
        "Mapping[str, Any] | None",
        ArgumentDefault::None,
        EVERY,
        "the constraint cost's thresholds by name, and penalize_in_reward (False takes the reward's \
         lift_deflection and hose_force terms out)",
    ),
    arg(
        "termination",
        "Mapping[str, float] | None",
        ArgumentDefault::None,
        EVERY,
        "the episode's own endings (0 is off): stall_progress_m over stall_time_s ends an episode whose arc \
         length grows less than that, cross_track_max_m one farther off the path (tighter than the system's)",
    ),
    arg(
        "task",
        "Mapping[str, Any] | None",
        ArgumentDefault::None,
        EVERY,
        "the path-following task's additions: turn_observation (the turn entries appended to the observation) \
         and penalty_cap (the penalty terms together at most that per step)",
    ),
    arg(
        "env_config",
        "str | os.PathLike | None",
        ArgumentDefault::None,
        EVERY,
        "the env config file the table arguments apply over (None: configs/env/mining.toml of config_dir)",
    ),
];

/// The env's arguments as the bindings hand them over: converted from Python, not yet checked. Its
/// `Default` holds [`ENV_ARGUMENTS`]' defaults.
#[derive(Debug, Clone)]
pub struct EnvArgs {
    pub num_envs: i64,
    pub threads: i64,
    /// "same_step", "next_step" or "disabled" ([`autoreset_mode`]).
    pub autoreset: String,
    pub path: String,
    /// A system name in configs/system/ or a file.
    pub system: String,
    pub overrides: Vec<Override>,
    pub config_dir: Option<PathBuf>,
    /// The env config file; default `configs/env/mining.toml`.
    pub env_config: Option<PathBuf>,
    pub reward: Option<LooseTable>,
    pub randomize: bool,
    /// Ranges replacing the env config's `[randomize]` ones.
    pub randomize_ranges: Option<LooseTable>,
    pub residual: Option<LooseTable>,
    pub hose_band: Option<LooseTable>,
    pub cost: Option<LooseTable>,
    pub termination: Option<LooseTable>,
    pub task: Option<LooseTable>,
    pub control_dt_s: Option<f64>,
    pub max_episode_steps: Option<i64>,
    pub action_mode: String,
    /// The seed the envs start from (env i from seed + i); None: stream 0.
    pub seed: Option<i64>,
}

impl Default for EnvArgs {
    fn default() -> Self {
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        EnvArgs {
            num_envs: DEFAULT_NUM_ENVS,
            threads: cores.min(DEFAULT_THREADS_MAX) as i64,
            autoreset: DEFAULT_AUTORESET_MODE.into(),
            path: DEFAULT_PATH.into(),
            system: DEFAULT_SYSTEM.into(),
            overrides: Vec::new(),
            config_dir: None,
            env_config: None,
            reward: None,
            randomize: false,
            randomize_ranges: None,
            residual: None,
            hose_band: None,
            cost: None,
            termination: None,
            task: None,
            control_dt_s: None,
            max_episode_steps: None,
            action_mode: DEFAULT_ACTION_MODE.into(),
            seed: None,
        }
    }
}

impl EnvArgs {
    /// The checked spec.
    pub fn spec(&self) -> Result<EnvSpec> {
        let (system_path, dir) = system_file(&self.system, &working_dir(), self.config_dir.as_deref(), "<arguments>")?;
        let system = load_system(&system_path, &self.overrides, "<overrides>")?;
        let env_file = match &self.env_config {
            Some(p) => p.clone(),
            None => dir.as_ref().map(|d| d.join("env").join("mining.toml")).ok_or_else(|| {
                ConfigError::single(
                    ARGS,
                    "env_config",
                    "",
                    "cannot find configs/env/mining.toml; set DEEPSEA_CONFIG_DIR or pass env_config",
                )
            })?,
        };
        let env = load_env_config(
            &env_file,
            &[
                ("reward", self.reward.as_ref()),
                ("randomize", self.randomize_ranges.as_ref()),
                ("residual", self.residual.as_ref()),
                ("hose_band", self.hose_band.as_ref()),
                ("cost", self.cost.as_ref()),
                ("termination", self.termination.as_ref()),
                ("task", self.task.as_ref()),
            ],
            self.control_dt_s,
            self.max_episode_steps,
        )?;
        let pipe_dt_s = system.solver.pipe_dt_s;
        if !crate::config::is_whole_number_of_steps(env.control_dt_s, pipe_dt_s) {
            // Rounded, the step taken and the step the reward pays for would differ (0.01 s stepped 0.1 s).
            let source = if self.control_dt_s.is_some() { ARGS.to_string() } else { env_file.display().to_string() };
            return Err(ConfigError::single(
                &source,
                "control_dt_s",
                env.control_dt_s.to_string(),
                format!("must be a whole number of pipeline steps: k × solver.pipe_dt_s ({pipe_dt_s} s) for k = 1, 2, 3, ..."),
            )
            .into());
        }
        if let Some(problem) = env.termination.check_against_system(system.limits.cross_track_max_m) {
            let source = if self.termination.is_some() { ARGS.to_string() } else { env_file.display().to_string() };
            return Err(ConfigError { source_name: source, problems: vec![problem] }.into());
        }
        if self.randomize {
            let problems = env.randomize.problems_with(&system);
            if !problems.is_empty() {
                let source =
                    if self.randomize_ranges.is_some() { ARGS.to_string() } else { env_file.display().to_string() };
                return Err(ConfigError { source_name: source, problems }.into());
            }
        }
        let path = path_source(&self.path, dir.as_deref())?;
        let action_mode = action_mode(&self.action_mode)?;
        Ok(EnvSpec { system, path, env, randomize: self.randomize, action_mode })
    }

    /// The checked spec's environments, reset.
    pub fn build(&self) -> Result<VecEnvCore> {
        let num_envs = count("num_envs", self.num_envs, MAX_ENVS)?;
        let threads = count("threads", self.threads, MAX_THREADS)?;
        let seed = self.seed.map(|v| seed_in(ARGS, "seed", v)).transpose()?;
        let autoreset = autoreset_mode(&self.autoreset)?;
        VecEnvCore::new(self.spec()?, num_envs, threads, autoreset, seed)
    }
}

/// A registered variant of the task (`configs/env/variants.toml`): the env's keyword arguments, its step
/// cap, and what it is for.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Variant {
    pub difficulty: String,
    pub description: String,
    pub success: String,
    /// Gymnasium's TimeLimit for it; None: the env config's `max_episode_steps`.
    #[serde(default)]
    pub max_episode_steps: Option<i64>,
    /// DeepSeaMiningEnv's keyword arguments (checked when an env is made, like any others).
    pub kwargs: toml::Table,
}

/// The variants in `path`, sorted by id, each step cap checked by the env's rule.
pub fn load_variants(path: &Path) -> std::result::Result<Vec<(String, Variant)>, ConfigError> {
    let source = path.display().to_string();
    let table = read_table(path, "variants file")?;
    let mut variants = Vec::with_capacity(table.len());
    for (id, value) in table {
        let variant: Variant = deserialize(value, &source).map_err(|mut e| {
            for p in &mut e.problems {
                p.key = if p.key.is_empty() { format!("\"{id}\"") } else { format!("\"{id}\".{}", p.key) };
            }
            e
        })?;
        if let Some(cap) = variant.max_episode_steps {
            episode_step_cap(cap).map_err(|_| {
                ConfigError::single(
                    &source,
                    format!("\"{id}\".max_episode_steps"),
                    cap.to_string(),
                    MAX_EPISODE_STEPS_ALLOWED,
                )
            })?;
        }
        variants.push((id, variant));
    }
    Ok(variants)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_argument_is_declared_once_and_the_defaults_agree_with_env_args() {
        let mut names: Vec<&str> = ENV_ARGUMENTS.iter().map(|a| a.name).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), ENV_ARGUMENTS.len(), "an argument declared twice");
        let find = |name: &str| ENV_ARGUMENTS.iter().find(|a| a.name == name).unwrap().default;
        let d = EnvArgs::default();
        assert_eq!(find("num_envs"), ArgumentDefault::Int(d.num_envs));
        assert_eq!(find("path"), ArgumentDefault::Str(DEFAULT_PATH));
        assert_eq!(d.path, DEFAULT_PATH);
        assert_eq!(find("system"), ArgumentDefault::Str(DEFAULT_SYSTEM));
        assert_eq!(d.system, DEFAULT_SYSTEM);
        assert_eq!(find("action_mode"), ArgumentDefault::Str(DEFAULT_ACTION_MODE));
        assert_eq!(d.action_mode, DEFAULT_ACTION_MODE);
        assert_eq!(find("autoreset_mode"), ArgumentDefault::Str(DEFAULT_AUTORESET_MODE));
        assert_eq!(d.autoreset, DEFAULT_AUTORESET_MODE);
        assert_eq!(find("randomize"), ArgumentDefault::Bool(d.randomize));
        let threads = ENV_ARGUMENTS.iter().find(|a| a.name == "threads").unwrap();
        assert!(threads.meaning.contains(&format!("at most {DEFAULT_THREADS_MAX}")), "{}", threads.meaning);
        assert!((1..=DEFAULT_THREADS_MAX as i64).contains(&d.threads));
    }
}
