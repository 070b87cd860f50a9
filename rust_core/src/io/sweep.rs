//! Sweep files (`deepsea sweep SWEEP.toml`): a grid of named levels over any settings, times seeds, with
//! optional seeded draws, expanded into self-contained episodes. Each [`SweepEpisode`] carries its
//! resolved system config, path and current, so a worker (a Ray node without the configs/ folder) needs
//! nothing but the episode to run it.
//!
//! ```toml
//! [sweep]
//! name = "operation_modes"
//! system = "paper"            # a name in configs/system/ or a file
//! controllers = ["baseline"]  # and trained ones: "pretrained", a run folder
//! seeds = 10                  # seeds 0..9, or a list of seeds
//! episodes_per_task = 6       # how many episodes one worker task runs (one Rust batch)
//!
//! [settings]                  # every episode
//! "path.source" = "random"
//!
//! [[axes]]                    # levels that each set several keys
//! name = "sediment"
//!   [[axes.levels]]
//!   name = "soft"
//!   "sediment.phi_deg" = 4.0
//!
//! [[axes]]                    # or one key's values
//! key = "ship.heave_amplitude_m"
//! values = [0.5, 1.0]
//!
//! [sample]                    # per episode, uniform draws from its own seeded stream
//! seed = 1
//! ranges = { "sediment.cohesion_pa" = [3000.0, 5000.0] }
//! ```
//!
//! Keys are a system key (dotted, as a scenario's `[overrides]`), or one of [`PATH_KEYS`],
//! [`CURRENT_KEYS`] and [`INITIAL_KEYS`]. In an irregular sea (`ship.sea.spectrum`), an episode's sea is
//! realised from its seed (hashed with the key) unless the sweep sets `ship.sea.seed`, over the system's.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::config::{SeaSpectrum, SystemConfig};
use crate::error::{ConfigError, Problem};
use crate::io::toml::{read_table, Override};
use crate::io::{load_system, system_file};
use crate::rl::{
    CURRENT_DIRECTION_DEG, CURRENT_SPEED_M_S, CURRENT_TURN_WITH_DEPTH_DEG, INITIAL_CROSS_TRACK_M, INITIAL_HEADING_DEG,
};
use crate::system::{LaneGeneratorSpec, PathSpec};

/// The path: `path.source` is `random` (the lane generator of configs/paths/random.toml, drawn from the
/// episode's seed, its ranges pinned or narrowed by the other keys), `mode_I`, `mode_II` or a path file.
pub const PATH_KEYS: [&str; 7] = [
    "path.source",
    "path.lanes",
    "path.lane_length_m",
    "path.lane_spacing_m",
    "path.turn_radius_m",
    "path.heading_deg",
    "path.cross_lane_length_m",
];
/// A current linear in depth between its surface and seafloor speeds; its direction is where it flows,
/// degrees counter-clockwise from the path's initial heading (0: along the first lane, 90: across it
/// from the right), turning by `turn_with_depth_deg` from the surface to the seafloor.
pub const CURRENT_KEYS: [&str; 4] =
    ["current.surface_speed_m_s", "current.bottom_speed_m_s", "current.direction_deg", "current.turn_with_depth_deg"];
/// The miner's start: metres left of the path's start, degrees turned from its heading.
pub const INITIAL_KEYS: [&str; 2] = ["initial.cross_track_m", "initial.heading_deg"];

/// The summary figures a row holds, in its column order after the episode's id, seed, controller, levels
/// and values.
pub const SUMMARY_COLUMNS: [&str; 24] = [
    "status",
    "path_completed",
    "time_s",
    "path_length_m",
    "path_s_reached_m",
    "cross_track_rms_m",
    "cross_track_max_m",
    "lift_deflection_max_deg",
    "lift_deflection_max_first_straight_deg",
    "lift_deflection_max_from_first_turn_deg",
    "hose_force_long_min_n",
    "hose_force_long_max_n",
    "hose_force_lat_absmax_n",
    "hose_force_vert_mean_n",
    "hose_force_vert_min_n",
    "hose_force_vert_max_n",
    "hose_max_tension_n",
    "lift_top_tension_min_n",
    "lift_top_tension_max_n",
    "buffer_clearance_min_m",
    "miner_unconverged_steps",
    "miner_commands_clipped_steps",
    "limit_violated",
    "failure",
];

/// Bounds on a sweep, so a typo does not plan a billion episodes.
pub const MAX_EPISODES: usize = 1_000_000;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum EpisodePath {
    Fixed(PathSpec),
    Generated { generator: LaneGeneratorSpec, seed: u64 },
}

#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct CurrentSetting {
    pub surface_speed_m_s: f64,
    pub bottom_speed_m_s: f64,
    pub direction_deg: f64,
    pub turn_with_depth_deg: f64,
}

/// One episode of a sweep, everything resolved.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepEpisode {
    /// Its place in the sweep's expansion (cells in axis order, the last axis fastest, seeds innermost):
    /// the key a resumed sweep skips finished episodes by.
    pub episode_id: u64,
    pub seed: u64,
    /// Who drives: "baseline" (the Rust controller, run by run::sweep) or a trained controller the Python
    /// front loads ("pretrained", a run folder, a model file) and drives through the env.
    pub controller: String,
    /// Each axis's name and this episode's level of it, in axis order.
    pub levels: Vec<(String, String)>,
    /// Every key the sweep sets, with this episode's value (sorted by key).
    pub values: BTreeMap<String, toml::Value>,
    pub system: SystemConfig,
    pub path: EpisodePath,
    pub current: CurrentSetting,
    pub initial_cross_track_m: f64,
    pub initial_heading_deg: f64,
    /// The path's length, m: the best guess of the episode's cost before it runs (a sweep hands out the
    /// longest first, so the last tasks are short and the workers finish together).
    pub path_length_m: f64,
}

/// A sweep file, expanded.
#[derive(Debug, Clone, Serialize)]
pub struct SweepPlan {
    pub name: String,
    pub controllers: Vec<String>,
    pub episodes_per_task: usize,
    pub axes: Vec<String>,
    /// Every key the sweep sets, sorted: a column each in the results.
    pub value_keys: Vec<String>,
    /// The results' columns, in order: `episode_id`, `seed`, `controller`, each axis's level (a key
    /// axis's is its key's value column), each value key, then [`SUMMARY_COLUMNS`] (run::sweep's rows).
    pub columns: Vec<String>,
    /// The summary's figures among them ([`SUMMARY_COLUMNS`]).
    pub summary_columns: &'static [&'static str],
    pub episodes: Vec<SweepEpisode>,
    /// The `[figure]` table as written: the Python front draws it and checks its column names.
    pub figure: Option<toml::Table>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Header {
    name: String,
    #[serde(default = "default_system")]
    system: String,
    #[serde(default = "default_controllers")]
    controllers: Vec<String>,
    seeds: toml::Value,
    #[serde(default = "default_per_task")]
    episodes_per_task: usize,
}

fn default_system() -> String {
    "paper".into()
}
fn default_controllers() -> Vec<String> {
    vec![BASELINE.into()]
}

/// The Rust baseline controller's name in `controllers`.
pub const BASELINE: &str = "baseline";
fn default_per_task() -> usize {
    8
}

struct Axis {
    name: String,
    levels: Vec<(String, toml::Table)>,
}

/// Reads and expands the sweep file `file`; `config_dir` as everywhere (io::lookup).
pub fn plan_sweep(file: &Path, config_dir: Option<&Path>) -> Result<SweepPlan, ConfigError> {
    let source = file.display().to_string();
    let mut table = read_table(file, "sweep")?;
    let mut problems = Vec::new();
    let bad = |key: &str, value: String, allowed: &str| Problem { key: key.into(), value, allowed: allowed.into() };

    // Every problem of the file at once: the header's, the tables', the axes' and the draws'.
    let header: Option<Header> = match table.remove("sweep") {
        Some(v) => {
            let (header, found) = crate::io::toml::deserialize_collecting::<Header>(v, &source);
            problems.extend(prefix(ConfigError { source_name: source.clone(), problems: found }, "sweep").problems);
            header
        }
        None => {
            problems.push(bad("sweep", String::new(), "is missing: a [sweep] table with name and seeds"));
            None
        }
    };
    let settings = match table.remove("settings") {
        None => toml::Table::new(),
        Some(toml::Value::Table(t)) => dotted(&t),
        Some(v) => {
            problems.push(bad("settings", v.to_string(), "must be a table of dotted keys"));
            toml::Table::new()
        }
    };
    let axes = parse_axes(table.remove("axes"), &mut problems);
    let sample = parse_sample(table.remove("sample"), &mut problems);
    let figure = match table.remove("figure") {
        None => None,
        Some(toml::Value::Table(t)) => Some(t),
        Some(v) => {
            problems.push(bad(
                "figure",
                v.to_string(),
                "must be a table (x, y, color, marker: columns of the results)",
            ));
            None
        }
    };
    for key in table.keys() {
        problems.push(bad(
            key,
            String::new(),
            "is not a sweep key; the tables are sweep, settings, axes, sample, figure",
        ));
    }
    let Some(header) = header else {
        return Err(ConfigError { source_name: source, problems });
    };

    let mut names = header.controllers.clone();
    names.sort();
    if header.controllers.is_empty()
        || names.iter().any(|c| c.trim().is_empty())
        || names.windows(2).any(|w| w[0] == w[1])
    {
        problems.push(bad(
            "sweep.controllers",
            format!("{:?}", header.controllers),
            "must be a list of different controllers: \"baseline\" (its gains are keys like controller.buffer_trail_distance_m), \"pretrained\", or a trained run's folder or model",
        ));
    }
    if !(1..=10_000).contains(&header.episodes_per_task) {
        problems.push(bad("sweep.episodes_per_task", header.episodes_per_task.to_string(), "must be 1 to 10000"));
    }
    let seeds_allowed =
        format!("must be a count from 1 to {MAX_EPISODES} (seeds 0 to count - 1) or a list of different integers >= 0");
    let seeds: Vec<u64> = match &header.seeds {
        toml::Value::Integer(n) if (1..=MAX_EPISODES as i64).contains(n) => (0..*n as u64).collect(),
        toml::Value::Array(list) if !list.is_empty() && list.iter().all(|v| v.as_integer().is_some_and(|i| i >= 0)) => {
            let seeds: Vec<u64> = list.iter().map(|v| v.as_integer().expect("checked") as u64).collect();
            let mut sorted = seeds.clone();
            sorted.sort_unstable();
            if let Some(w) = sorted.windows(2).find(|w| w[0] == w[1]) {
                problems.push(bad(
                    "sweep.seeds",
                    header.seeds.to_string(),
                    &format!("lists seed {} twice; {seeds_allowed}", w[0]),
                ));
            }
            seeds
        }
        other => {
            problems.push(bad("sweep.seeds", other.to_string(), &seeds_allowed));
            Vec::new()
        }
    };
    // Checked: a product that wraps would plan an empty or truncated sweep.
    let cells = axes.iter().try_fold(1usize, |n, a| n.checked_mul(a.levels.len().max(1))).unwrap_or(usize::MAX);
    let total = cells.saturating_mul(seeds.len()).saturating_mul(header.controllers.len());
    if total > MAX_EPISODES {
        problems.push(bad(
            "sweep.seeds",
            format!("{} seeds x {cells} cells = {total} episodes", seeds.len()),
            &format!("at most {MAX_EPISODES} episodes"),
        ));
    }
    // Every key the settings, a level or the draws set, and where: a key set in two places would be run
    // with one value and labelled with the other's level. (Keys are checked per episode: the path,
    // current and initial keys by name, the rest when the system loads with them.)
    let mut setters: BTreeMap<&str, Vec<String>> = BTreeMap::new();
    for key in settings.keys() {
        setters.entry(key).or_default().push("settings".into());
    }
    for axis in &axes {
        let keys: std::collections::BTreeSet<&String> = axis.levels.iter().flat_map(|(_, l)| l.keys()).collect();
        for key in keys {
            setters.entry(key).or_default().push(format!("axis {}", axis.name));
        }
    }
    if let Some(s) = &sample {
        for (key, _) in &s.ranges {
            setters.entry(key).or_default().push("sample.ranges".into());
        }
    }
    for (key, by) in &setters {
        if by.len() > 1 {
            problems.push(bad(
                key,
                String::new(),
                &format!("is set by {}: set each key in one place", by.join(" and ")),
            ));
        }
    }
    let value_keys: Vec<String> = setters.keys().map(|k| k.to_string()).collect();
    if !problems.is_empty() {
        return Err(ConfigError { source_name: source, problems });
    }

    let (system_path, config_dir) =
        system_file(&header.system, file.parent().unwrap_or(Path::new(".")), config_dir, &source)?;
    let generator_file = config_dir.as_ref().map(|d| d.join("paths").join("random.toml"));
    let base_dir = file.parent().map(Path::to_path_buf).unwrap_or_default();
    let mut resolver =
        Resolver { system_path, config_dir, generator_file, generator: None, base_dir, systems: BTreeMap::new() };

    let mut episodes = Vec::with_capacity(total);
    let mut index = vec![0usize; axes.len()];
    // Controllers outermost, so each one's episodes are a block of ids and the others' keep theirs.
    for (controller, _cell) in header.controllers.iter().flat_map(|c| (0..cells).map(move |k| (c, k))) {
        let mut values: BTreeMap<String, toml::Value> = settings.iter().map(|(k, v)| (k.clone(), v.clone())).collect();
        let mut levels = Vec::with_capacity(axes.len());
        for (axis, &i) in axes.iter().zip(&index) {
            let (level_name, level) = &axis.levels[i];
            levels.push((axis.name.clone(), level_name.clone()));
            values.extend(level.iter().map(|(k, v)| (k.clone(), v.clone())));
        }
        for &seed in &seeds {
            let mut values = values.clone();
            if let Some(s) = &sample {
                // A stream per key and seed: a draw does not depend on which other episodes are planned or
                // which other keys are drawn, and shares no stream with the path generator (seeded by the
                // episode's seed alone).
                for (key, [lo, hi]) in &s.ranges {
                    let mut rng = ChaCha8Rng::seed_from_u64(s.seed ^ key_hash(key));
                    rng.set_stream(seed);
                    let v = if hi > lo { rng.random_range(*lo..*hi) } else { *lo };
                    values.insert(key.clone(), toml::Value::Float(v));
                }
            }
            let what = format!("{source}: episode {} ({})", episodes.len(), describe(controller, &levels, seed));
            let mut episode =
                resolver.episode(episodes.len() as u64, seed, controller, levels.clone(), values, &what)?;
            fill_defaults(&mut episode, &value_keys);
            show_draws(&mut episode);
            episodes.push(episode);
        }
        // The last axis fastest.
        for k in (0..axes.len()).rev() {
            index[k] += 1;
            if index[k] < axes[k].levels.len() {
                break;
            }
            index[k] = 0;
        }
    }
    let levels = axes.iter().map(|a| &a.name).filter(|name| !value_keys.contains(name));
    let columns = ["episode_id", "seed", "controller"]
        .into_iter()
        .map(String::from)
        .chain(levels.cloned())
        .chain(value_keys.iter().cloned())
        .chain(SUMMARY_COLUMNS.iter().map(|c| c.to_string()))
        .collect();
    Ok(SweepPlan {
        name: header.name,
        controllers: header.controllers,
        episodes_per_task: header.episodes_per_task,
        axes: axes.into_iter().map(|a| a.name).collect(),
        value_keys,
        columns,
        summary_columns: &SUMMARY_COLUMNS,
        episodes,
        figure,
    })
}

/// The value in force of every swept key an episode's levels leave alone (the system's, the generator's,
/// or no current and a start on the path), so each row of the table says what it ran.
fn fill_defaults(episode: &mut SweepEpisode, value_keys: &[String]) {
    let system = serde_json::to_value(&episode.system).expect("a config always serialises");
    let generator = match &episode.path {
        EpisodePath::Generated { generator, .. } => {
            Some(serde_json::to_value(generator).expect("a spec always serialises"))
        }
        EpisodePath::Fixed(_) => None,
    };
    for key in value_keys {
        if episode.values.contains_key(key) {
            continue;
        }
        let found: Option<serde_json::Value> = if key == "path.source" {
            None
        } else if let Some(k) = key.strip_prefix("path.") {
            generator.as_ref().and_then(|g| g.get(k).cloned())
        } else if CURRENT_KEYS.contains(&key.as_str()) || INITIAL_KEYS.contains(&key.as_str()) {
            Some(serde_json::json!(0.0))
        } else {
            key.split('.').try_fold(&system, |v, part| v.get(part)).cloned()
        };
        if let Some(v) = found.and_then(|v| toml::Value::try_from(v).ok()) {
            episode.values.insert(key.clone(), v);
        }
    }
}

/// A generated path's keys set as ranges show what the episode's seed drew from them, so the row says
/// which lane length (say) it ran, not the range it came from.
fn show_draws(episode: &mut SweepEpisode) {
    let EpisodePath::Generated { generator, seed } = &episode.path else { return };
    let d = generator.draws(*seed);
    let drawn = [
        ("path.lanes", toml::Value::Integer(d.lanes.into())),
        ("path.lane_length_m", toml::Value::Float(d.lane_length_m)),
        ("path.lane_spacing_m", toml::Value::Float(d.lane_spacing_m)),
        ("path.turn_radius_m", toml::Value::Float(d.turn_radius_m)),
        ("path.heading_deg", toml::Value::Float(d.heading_deg)),
        ("path.cross_lane_length_m", toml::Value::Float(d.cross_lane_length_m)),
    ];
    for (key, value) in drawn {
        if let Some(v) = episode.values.get_mut(key) {
            *v = value;
        }
    }
}

/// The system key of an irregular sea's seed, which a sweep sets from each episode's seed.
const SEA_SEED_KEY: &str = "ship.sea.seed";

/// FNV-1a of a key: a fixed, platform-independent hash (std's hasher is seeded per process).
fn key_hash(key: &str) -> u64 {
    key.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3))
}

fn describe(controller: &str, levels: &[(String, String)], seed: u64) -> String {
    let mut parts = vec![format!("controller {controller}")];
    parts.extend(levels.iter().map(|(a, l)| format!("{a} = {l}")));
    parts.push(format!("seed {seed}"));
    parts.join(", ")
}

fn prefix(mut e: ConfigError, table: &str) -> ConfigError {
    for p in &mut e.problems {
        p.key = if p.key == "(file)" { table.to_string() } else { format!("{table}.{}", p.key) };
    }
    e
}

fn parse_axes(value: Option<toml::Value>, problems: &mut Vec<Problem>) -> Vec<Axis> {
    let Some(value) = value else { return Vec::new() };
    let toml::Value::Array(items) = value else {
        problems.push(Problem {
            key: "axes".into(),
            value: value.to_string(),
            allowed: "must be an array of tables ([[axes]])".into(),
        });
        return Vec::new();
    };
    let mut axes = Vec::new();
    for (i, item) in items.into_iter().enumerate() {
        let at = format!("axes[{i}]");
        let toml::Value::Table(mut t) = item else {
            problems.push(Problem { key: at, value: String::new(), allowed: "must be a table".into() });
            continue;
        };
        let key = t.remove("key");
        let key_name = key.as_ref().and_then(|k| k.as_str().map(String::from));
        let name = t.remove("name").and_then(|v| v.as_str().map(String::from)).or_else(|| key_name.clone());
        let levels = match (key, t.remove("values"), t.remove("levels")) {
            (Some(toml::Value::String(key)), Some(toml::Value::Array(values)), None) => values
                .into_iter()
                .map(|v| {
                    let label = match &v {
                        toml::Value::String(s) => s.clone(),
                        other => other.to_string(),
                    };
                    (label, toml::Table::from_iter([(key.clone(), v)]))
                })
                .collect::<Vec<_>>(),
            (None, None, Some(toml::Value::Array(levels))) => {
                let mut out = Vec::new();
                for (j, level) in levels.into_iter().enumerate() {
                    match level {
                        toml::Value::Table(mut l) => match l.remove("name") {
                            Some(toml::Value::String(n)) => out.push((n, dotted(&l))),
                            _ => problems.push(Problem {
                                key: format!("{at}.levels[{j}].name"),
                                value: String::new(),
                                allowed: "must be the level's name (a string)".into(),
                            }),
                        },
                        _ => problems.push(Problem {
                            key: format!("{at}.levels[{j}]"),
                            value: String::new(),
                            allowed: "must be a table ([[axes.levels]])".into(),
                        }),
                    }
                }
                out
            }
            _ => {
                problems.push(Problem {
                    key: at.clone(),
                    value: String::new(),
                    allowed:
                        "must have either key = \"dotted.key\" and values = [...], or name and [[axes.levels]] tables"
                            .into(),
                });
                continue;
            }
        };
        for extra in t.keys() {
            problems.push(Problem {
                key: format!("{at}.{extra}"),
                value: String::new(),
                allowed: "is not an axis key (name, key, values, levels)".into(),
            });
        }
        let Some(name) = name else {
            problems.push(Problem { key: format!("{at}.name"), value: String::new(), allowed: "is missing".into() });
            continue;
        };
        if levels.is_empty() {
            problems.push(Problem {
                key: format!("{at} ({name})"),
                value: "[]".into(),
                allowed: "needs at least one level".into(),
            });
        }
        let mut names: Vec<&String> = levels.iter().map(|(n, _)| n).collect();
        names.sort();
        if names.windows(2).any(|w| w[0] == w[1]) {
            problems.push(Problem {
                key: format!("{at} ({name})"),
                value: String::new(),
                allowed: "level names must differ".into(),
            });
        }
        if ["episode_id", "seed", "controller"].contains(&name.as_str())
            || SUMMARY_COLUMNS.contains(&name.as_str())
            || (name.contains('.') && key_name.as_deref() != Some(name.as_str()))
        {
            problems.push(Problem { key: format!("{at}.name"), value: format!("\"{name}\""), allowed: "is a column of the results already (episode_id, seed, controller, a summary figure, or a dotted key)".into() });
        }
        if axes.iter().any(|a: &Axis| a.name == name) {
            problems.push(Problem {
                key: format!("{at}.name"),
                value: format!("\"{name}\""),
                allowed: "axis names must differ".into(),
            });
        }
        axes.push(Axis { name, levels });
    }
    axes
}

struct Sample {
    seed: u64,
    ranges: Vec<(String, [f64; 2])>,
}

fn parse_sample(value: Option<toml::Value>, problems: &mut Vec<Problem>) -> Option<Sample> {
    let toml::Value::Table(mut t) = value? else {
        problems.push(Problem {
            key: "sample".into(),
            value: String::new(),
            allowed: "must be a table with seed and ranges".into(),
        });
        return None;
    };
    let seed = match t.remove("seed") {
        Some(toml::Value::Integer(s)) if s >= 0 => s as u64,
        other => {
            problems.push(Problem {
                key: "sample.seed".into(),
                value: other.map(|v| v.to_string()).unwrap_or_default(),
                allowed: "must be an integer >= 0".into(),
            });
            0
        }
    };
    let mut ranges = Vec::new();
    match t.remove("ranges") {
        Some(toml::Value::Table(r)) => {
            for (key, v) in dotted(&r) {
                let pair = v.as_array().filter(|a| a.len() == 2).and_then(|a| Some([number(&a[0])?, number(&a[1])?]));
                match pair {
                    // Its width finite too: the uniform draw needs hi - lo.
                    Some([lo, hi]) if lo <= hi && (hi - lo).is_finite() => ranges.push((key, [lo, hi])),
                    _ => problems.push(Problem {
                        key: format!("sample.ranges.{key}"),
                        value: v.to_string(),
                        allowed: "must be [min, max], finite, min <= max, with a finite width".into(),
                    }),
                }
            }
        }
        other => problems.push(Problem {
            key: "sample.ranges".into(),
            value: other.map(|v| v.to_string()).unwrap_or_default(),
            allowed: "must be a table of dotted keys to [min, max]".into(),
        }),
    }
    for extra in t.keys() {
        problems.push(Problem {
            key: format!("sample.{extra}"),
            value: String::new(),
            allowed: "is not a sample key (seed, ranges)".into(),
        });
    }
    Some(Sample { seed, ranges })
}

/// `table` with nested tables flattened to dotted keys, so `sediment.phi_deg = 4.0` (a nested table in
/// TOML) and `"sediment.phi_deg" = 4.0` mean the same, as in a scenario's `[overrides]`.
fn dotted(table: &toml::Table) -> toml::Table {
    crate::io::toml::flatten_dotted(table).into_iter().collect()
}

fn number(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Float(f) => Some(*f),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

struct Resolver {
    /// The sweep file's folder: a relative path file is found from there, wherever the command runs.
    base_dir: PathBuf,
    system_path: PathBuf,
    config_dir: Option<PathBuf>,
    generator_file: Option<PathBuf>,
    /// configs/paths/random.toml's `[random]` table, read once.
    generator: Option<toml::Table>,
    /// Systems already loaded, by their overrides' text: a grid repeats the same few many times.
    systems: BTreeMap<String, SystemConfig>,
}

impl Resolver {
    fn episode(
        &mut self,
        episode_id: u64,
        seed: u64,
        controller: &str,
        levels: Vec<(String, String)>,
        values: BTreeMap<String, toml::Value>,
        what: &str,
    ) -> Result<SweepEpisode, ConfigError> {
        let mut problems = Vec::new();
        let mut overrides: Vec<Override> = Vec::new();
        let mut path_values = BTreeMap::new();
        let mut current = CurrentSetting::default();
        let (mut cross_track_m, mut heading_deg) = (0.0, 0.0);
        for (key, v) in &values {
            let mut float = |slot: &mut f64| match number(v) {
                Some(x) if x.is_finite() => *slot = x,
                _ => problems.push(Problem {
                    key: key.clone(),
                    value: v.to_string(),
                    allowed: "must be a finite number".into(),
                }),
            };
            match key.as_str() {
                k if PATH_KEYS.contains(&k) => {
                    path_values.insert(k.trim_start_matches("path.").to_string(), v.clone());
                }
                "current.surface_speed_m_s" => float(&mut current.surface_speed_m_s),
                "current.bottom_speed_m_s" => float(&mut current.bottom_speed_m_s),
                "current.direction_deg" => float(&mut current.direction_deg),
                "current.turn_with_depth_deg" => float(&mut current.turn_with_depth_deg),
                "initial.cross_track_m" => float(&mut cross_track_m),
                "initial.heading_deg" => float(&mut heading_deg),
                k if k.starts_with("path.") || k.starts_with("current.") || k.starts_with("initial.") => {
                    problems.push(Problem {
                        key: key.clone(),
                        value: v.to_string(),
                        allowed: format!(
                            "is not a sweep key; known: {}",
                            PATH_KEYS
                                .iter()
                                .chain(&CURRENT_KEYS)
                                .chain(&INITIAL_KEYS)
                                .copied()
                                .collect::<Vec<_>>()
                                .join(", ")
                        ),
                    })
                }
                _ => overrides.push((key.clone(), v.clone())),
            }
        }
        // The env's randomisation bounds (rl::randomize): what the static start is verified for.
        for (key, value, [lo, hi]) in [
            ("current.surface_speed_m_s", current.surface_speed_m_s, CURRENT_SPEED_M_S),
            ("current.bottom_speed_m_s", current.bottom_speed_m_s, CURRENT_SPEED_M_S),
            ("current.direction_deg", current.direction_deg, CURRENT_DIRECTION_DEG),
            ("current.turn_with_depth_deg", current.turn_with_depth_deg, CURRENT_TURN_WITH_DEPTH_DEG),
            ("initial.cross_track_m", cross_track_m, INITIAL_CROSS_TRACK_M),
            ("initial.heading_deg", heading_deg, INITIAL_HEADING_DEG),
        ] {
            if !(lo..=hi).contains(&value) {
                problems.push(Problem {
                    key: key.into(),
                    value: value.to_string(),
                    allowed: format!("must be within [{lo}, {hi}]"),
                });
            }
        }
        if !problems.is_empty() {
            return Err(ConfigError { source_name: what.to_string(), problems });
        }
        let overrides_key = format!("{overrides:?}");
        let mut system = match self.systems.get(&overrides_key) {
            Some(s) => s.clone(),
            None => {
                let s = load_system(&self.system_path, &overrides, what)?;
                self.systems.insert(overrides_key, s.clone());
                s
            }
        };
        // In an irregular sea each seed sees its own realisation, unless the sweep sets one; hashed with the
        // key, so the sea shares no stream with the path generator (seeded by the episode's seed alone).
        if system.ship.sea.spectrum != SeaSpectrum::Regular && !values.contains_key(SEA_SEED_KEY) {
            system.ship.sea.seed = (seed ^ key_hash(SEA_SEED_KEY)) & (u64::MAX >> 1);
        }
        let path = self.path(path_values, seed, what)?;
        let path_length_m = match &path {
            EpisodePath::Fixed(spec) => crate::system::MiningPath::new(spec, what)?.length_m,
            EpisodePath::Generated { generator, seed } => generator.generate(*seed, [0.0, 0.0]).length_m,
        };
        Ok(SweepEpisode {
            episode_id,
            seed,
            controller: controller.to_string(),
            levels,
            values,
            system,
            path,
            current,
            initial_cross_track_m: cross_track_m,
            initial_heading_deg: heading_deg,
            path_length_m,
        })
    }

    fn generator(&mut self, what: &str) -> Result<&toml::Table, ConfigError> {
        if self.generator.is_none() {
            let file = self.generator_file.as_ref().ok_or_else(|| {
                ConfigError::single(
                    what,
                    "path.source",
                    "\"random\"",
                    "cannot find configs/paths/random.toml; set DEEPSEA_CONFIG_DIR",
                )
            })?;
            match read_table(file, "generator")?.remove("random") {
                Some(toml::Value::Table(t)) => self.generator = Some(t),
                _ => return Err(ConfigError::single(file.display().to_string(), "random", "", "is missing")),
            }
        }
        Ok(self.generator.as_ref().expect("read above"))
    }

    fn path(
        &mut self,
        mut values: BTreeMap<String, toml::Value>,
        seed: u64,
        what: &str,
    ) -> Result<EpisodePath, ConfigError> {
        let source = match values.remove("source") {
            None => "random".to_string(),
            Some(toml::Value::String(s)) => s,
            Some(v) => {
                return Err(ConfigError::single(
                    what,
                    "path.source",
                    v.to_string(),
                    "must be \"random\", \"mode_I\", \"mode_II\" or a path file",
                ))
            }
        };
        if source != "random" {
            if let Some(key) = values.keys().next() {
                return Err(ConfigError::single(
                    what,
                    format!("path.{key}"),
                    format!("with path.source = \"{source}\""),
                    "sets the random lane generator's ranges: only with path.source = \"random\"",
                ));
            }
            let file = match crate::io::env::path_name(&source) {
                Some(name) => {
                    let dir = self.config_dir.as_ref().ok_or_else(|| {
                        ConfigError::single(
                            what,
                            "path.source",
                            format!("\"{source}\""),
                            "cannot find a configs/ folder; set DEEPSEA_CONFIG_DIR or give a path file",
                        )
                    })?;
                    dir.join("paths").join(format!("{name}.toml"))
                }
                None => {
                    let file = self.base_dir.join(&source);
                    if !file.is_file() {
                        return Err(ConfigError::single(what, "path.source", format!("\"{source}\""), format!("must be \"random\", \"mode_I\", \"mode_II\" or a path file (relative to the sweep file's folder, {}) that exists", self.base_dir.display())));
                    }
                    file
                }
            };
            let spec: PathSpec = crate::io::toml::read_typed(&file, "path")?;
            return Ok(EpisodePath::Fixed(spec));
        }
        let mut random = self.generator(what)?.clone();
        for (key, v) in values {
            // A single value pins the range.
            let range = match v {
                toml::Value::Array(a) => toml::Value::Array(a),
                other => toml::Value::Array(vec![other.clone(), other]),
            };
            random.insert(key, range);
        }
        let spec: LaneGeneratorSpec =
            crate::io::toml::deserialize(toml::Value::Table(random), what).map_err(|e| prefix(e, "path"))?;
        let generator = LaneGeneratorSpec::checked(spec, what).map_err(|mut e| {
            for p in &mut e.problems {
                p.key = p.key.replacen("random.", "path.", 1);
            }
            e
        })?;
        Ok(EpisodePath::Generated { generator, seed })
    }
}
