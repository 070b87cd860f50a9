//! Scenario files: a system, the components to simulate (the miner alone, or the pipeline with or
//! without its hose), piecewise-constant commands; checked and bound to their system here, run by
//! [`crate::run::scenario`]. `deepsea simulate` and `deepsea_gym.simulate` are thin fronts of the two.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::config::SystemConfig;
use crate::error::{significant, ConfigError, Problem, Result};
use crate::io::system::load_system_with_problems;
use crate::io::toml::{deserialize, deserialize_collecting, flatten_dotted, parse_table, read_text};
use crate::io::{system_file, Override};

/// Components a scenario may name.
pub const KNOWN_COMPONENTS: [&str; 5] = ["miner", "ship", "lift_pipe", "buffer", "hose"];
/// The component sets a scenario may simulate together.
pub const COMPONENT_SETS: [&[&str]; 3] =
    [&["miner"], &["ship", "lift_pipe", "buffer"], &["ship", "lift_pipe", "buffer", "hose"]];

/// What a scenario simulates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ScenarioKind {
    Miner,
    /// Ship, lift pipe and a freely hanging buffer.
    Pipeline,
    /// Ship, lift pipe, buffer and the hose, its lower end held at `[hose_end]`.
    PipelineWithHose,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioSpec {
    /// A name in `configs/system/` or a path to a system file.
    pub system: String,
    pub components: Vec<String>,
    pub duration_s: f64,
    /// Time between output rows, s.
    pub sample_interval_s: f64,
    /// System keys by dotted path (nested tables are flattened to dotted paths).
    #[serde(default)]
    pub overrides: toml::Table,
    #[serde(default)]
    pub initial: InitialPose,
    #[serde(default)]
    pub controls: Vec<Control>,
    /// The current profile (still water when absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub current: Option<CurrentTable>,
    /// Ship heave, overriding the system's `ship.heave_*`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub waves: Option<WavesTable>,
    /// Where the hose's lower end is held (with "hose" in components).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hose_end: Option<HoseEnd>,
}

/// The hose's lower attachment: a fixed seafloor point, or one moved along `track` (piecewise linear in
/// time, held at its last point).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HoseEnd {
    pub x_m: f64,
    pub y_m: f64,
    /// Height of the attachment above the seafloor, m.
    #[serde(default)]
    pub height_above_seafloor_m: f64,
    /// Heading of the attachment's frame (x forward), degrees counter-clockwise from east; while it moves
    /// along a track the frame faces the direction of travel.
    #[serde(default)]
    pub heading_deg: f64,
    #[serde(default)]
    pub track: Vec<TrackPoint>,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrackPoint {
    pub t_s: f64,
    pub x_m: f64,
    pub y_m: f64,
}

impl HoseEnd {
    /// Horizontal position and heading (rad) at `t_s`.
    pub fn at(&self, t_s: f64) -> ([f64; 2], f64) {
        let fixed = ([self.x_m, self.y_m], self.heading_deg.to_radians());
        let mut points = vec![TrackPoint { t_s: 0.0, x_m: self.x_m, y_m: self.y_m }];
        points.extend(self.track.iter().copied());
        for w in points.windows(2) {
            let (a, b) = (w[0], w[1]);
            if t_s <= b.t_s {
                if t_s < a.t_s {
                    return ([a.x_m, a.y_m], fixed.1);
                }
                let f = if b.t_s > a.t_s { (t_s - a.t_s) / (b.t_s - a.t_s) } else { 1.0 };
                let heading = if (b.x_m - a.x_m).hypot(b.y_m - a.y_m) > 1e-9 {
                    (b.y_m - a.y_m).atan2(b.x_m - a.x_m)
                } else {
                    fixed.1
                };
                return ([a.x_m + f * (b.x_m - a.x_m), a.y_m + f * (b.y_m - a.y_m)], heading);
            }
        }
        let last = points[points.len() - 1];
        ([last.x_m, last.y_m], fixed.1)
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CurrentTable {
    pub profile: Vec<crate::physics::CurrentPoint>,
}

#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WavesTable {
    pub heave_amplitude_m: Option<f64>,
    pub heave_period_s: Option<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InitialPose {
    /// Miner position and heading.
    pub x_m: f64,
    pub y_m: f64,
    pub yaw_deg: f64,
    /// Ship's hang-off point, horizontal.
    pub ship_x_m: f64,
    pub ship_y_m: f64,
}

/// Commands from `t_s` on; a command left out keeps its previous value (0 before the first).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Control {
    pub t_s: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub left_track_m_s: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub right_track_m_s: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ship_vx_m_s: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ship_vy_m_s: Option<f64>,
}

/// A scenario checked and bound to its system, ready to run.
#[derive(Debug, Clone)]
pub struct PreparedScenario {
    pub spec: ScenarioSpec,
    pub source_name: String,
    pub system_path: PathBuf,
    pub system: SystemConfig,
    /// Step actually used: the configured step shrunk so a whole number of steps fills a sample interval.
    pub dt_s: f64,
    pub steps_per_sample: usize,
    pub samples: usize,
    pub kind: ScenarioKind,
    /// Commands (left track, right track, ship vx, ship vy) in force from each control's time on.
    pub schedule: Vec<(f64, [f64; 4])>,
    pub current: crate::physics::CurrentProfile,
}

/// Reads, checks and binds a scenario file.
pub fn prepare_file(path: &Path, config_dir: Option<&Path>) -> Result<PreparedScenario> {
    let source_name = path.display().to_string();
    let text = read_text(path, "scenario")?;
    let (spec, problems) =
        deserialize_collecting::<ScenarioSpec>(toml::Value::Table(parse_table(&text, &source_name)?), &source_name);
    let Some(spec) = spec else { return Err(ConfigError { source_name, problems }.into()) };
    let base = path.parent().map(Path::to_path_buf).unwrap_or_else(|| PathBuf::from("."));
    prepare_with(spec, problems, &source_name, &base, config_dir)
}

/// Reads, checks and binds a scenario given as JSON text (a Python dict's): every problem at once, as for a
/// file. Through a TOML value, the file's own path: a JSON null, which TOML has not, is refused as such.
pub fn prepare_json(
    text: &str,
    source_name: &str,
    base_dir: &Path,
    config_dir: Option<&Path>,
) -> Result<PreparedScenario> {
    let not_a_table = |e: &dyn std::fmt::Display| {
        ConfigError::single(source_name, "(scenario)", "", format!("is not a valid scenario table: {e}"))
    };
    let value: serde_json::Value = serde_json::from_str(text).map_err(|e| not_a_table(&e))?;
    let value = toml::Value::try_from(value).map_err(|e| not_a_table(&e))?;
    let (spec, problems) = deserialize_collecting::<ScenarioSpec>(value, source_name);
    let Some(spec) = spec else { return Err(ConfigError { source_name: source_name.to_string(), problems }.into()) };
    prepare_with(spec, problems, source_name, base_dir, config_dir)
}

/// Checks a scenario and binds it to its system; `base_dir` resolves relative system paths. Four steps:
/// the scenario's own values, the system it names, the command schedule against that system's drives,
/// and the time grid.
pub fn prepare(
    spec: ScenarioSpec,
    source_name: &str,
    base_dir: &Path,
    config_dir: Option<&Path>,
) -> Result<PreparedScenario> {
    prepare_with(spec, Vec::new(), source_name, base_dir, config_dir)
}

/// [`prepare`] after the problems already found in the file (unknown keys, types): every problem of the
/// scenario is reported at once, its own beside those of the values its overrides set and of its commands.
fn prepare_with(
    spec: ScenarioSpec,
    mut problems: Vec<Problem>,
    source_name: &str,
    base_dir: &Path,
    config_dir: Option<&Path>,
) -> Result<PreparedScenario> {
    let kind = check_spec(&spec).map_err(|found| problems.extend(found)).ok();
    // An error of this scenario's own (its system's name, an override's key) comes with the problems found
    // before it; one of another file is that file's.
    let with_problems_so_far = |mut e: ConfigError, mut problems: Vec<Problem>| {
        if e.source_name == source_name {
            problems.append(&mut e.problems);
            e.problems = problems;
        }
        e
    };
    let system_path = match system_file(&spec.system, base_dir, config_dir, source_name) {
        Ok((path, _)) => path,
        Err(e) => return Err(with_problems_so_far(e, problems).into()),
    };
    let overrides = spec.dotted_overrides();
    let (system, system_problems) = match load_system_with_problems(&system_path, &overrides, source_name) {
        Ok(found) => found,
        Err(e) => return Err(with_problems_so_far(e, problems).into()),
    };
    if system_problems.iter().all(|p| overrides.iter().any(|(k, _)| *k == p.key)) {
        // The values this scenario's overrides set: its own problems.
        problems.extend(system_problems);
    } else {
        // A fault of the system file itself is that file's, reported under its name.
        return Err(ConfigError { source_name: system_path.display().to_string(), problems: system_problems }.into());
    }
    if let (Some(system), Some(ScenarioKind::PipelineWithHose)) = (&system, kind) {
        problems.extend(hose_reach_problems(&spec, system));
    }
    let schedule =
        system.as_ref().and_then(|system| command_schedule(&spec, system).map_err(|found| problems.extend(found)).ok());
    let (Some(kind), Some(system), Some(schedule), true) = (kind, system, schedule, problems.is_empty()) else {
        return Err(ConfigError { source_name: source_name.to_string(), problems }.into());
    };
    let base_dt = match kind {
        ScenarioKind::Miner => system.solver.dt_s,
        ScenarioKind::Pipeline | ScenarioKind::PipelineWithHose => system.solver.pipe_dt_s,
    };
    let steps_per_sample = (spec.sample_interval_s / base_dt - 1e-9).ceil().max(1.0) as usize;
    let dt_s = spec.sample_interval_s / steps_per_sample as f64;
    let samples_f = (spec.duration_s / spec.sample_interval_s + 1e-9).floor() + 1.0;
    // Before the count is cast; a run that holds its samples checks their bytes when it knows its row.
    crate::io::columns::check_sample_count(
        source_name,
        samples_f,
        ("duration_s", spec.duration_s),
        ("sample_interval_s", spec.sample_interval_s),
    )?;
    let samples = samples_f as usize;
    let current = spec.current.as_ref().map(|c| crate::physics::CurrentProfile::new(&c.profile)).unwrap_or_default();
    Ok(PreparedScenario {
        spec,
        source_name: source_name.to_string(),
        system_path,
        system,
        dt_s,
        steps_per_sample,
        samples,
        kind,
        current,
        schedule,
    })
}

/// A hose end the hose cannot reach, found before the run: its start from the buffer hanging below the
/// ship's start, each track point from there plus the ship's top speed × its time (the farthest the ship can
/// have taken the buffer by then), and a track faster than the miner that carries the end can drive.
fn hose_reach_problems(spec: &ScenarioSpec, system: &SystemConfig) -> Vec<Problem> {
    let Some(end) = &spec.hose_end else { return Vec::new() };
    let mut problems = Vec::new();
    let hose_m = system.hose.length_m;
    let drop_m = system.buffer_above_seafloor_m() - end.height_above_seafloor_m;
    let reach_m = (hose_m * hose_m - drop_m * drop_m).max(0.0).sqrt();
    let ship = [spec.initial.ship_x_m, spec.initial.ship_y_m];
    let from_ship = |x: f64, y: f64| (x - ship[0]).hypot(y - ship[1]);
    let start_m = from_ship(end.x_m, end.y_m);
    if start_m >= reach_m {
        problems.push(Problem {
            key: "hose_end".into(),
            value: format!("({}, {})", significant(end.x_m), significant(end.y_m)),
            allowed: format!(
                "must be within {} m (horizontally) of the ship's start ({}, {}), which the hose ({hose_m} m, \
                 {} m of it taken by the drop from the buffer) reaches; it is {} m away",
                significant(reach_m),
                significant(ship[0]),
                significant(ship[1]),
                significant(drop_m.max(0.0)),
                significant(start_m)
            ),
        });
    }
    let max_ship = system.ship.max_speed_m_s;
    let max_end = system.miner.drive.max_speed_m_s;
    let mut previous = TrackPoint { t_s: 0.0, x_m: end.x_m, y_m: end.y_m };
    for (i, p) in end.track.iter().enumerate() {
        let within_m = reach_m + max_ship * p.t_s;
        let away_m = from_ship(p.x_m, p.y_m);
        if p.t_s.is_finite() && away_m >= within_m {
            problems.push(Problem {
                key: format!("hose_end.track[{i}]"),
                value: format!("({}, {})", significant(p.x_m), significant(p.y_m)),
                allowed: format!(
                    "must be within {} m of the ship's start by t = {} s (the hose's reach plus the ship's top \
                     speed {max_ship} m/s × t); it is {} m away",
                    significant(within_m),
                    significant(p.t_s),
                    significant(away_m)
                ),
            });
        }
        let dt_s = p.t_s - previous.t_s;
        let speed = (p.x_m - previous.x_m).hypot(p.y_m - previous.y_m) / dt_s;
        if dt_s > 0.0 && speed > max_end {
            problems.push(Problem {
                key: format!("hose_end.track[{i}]"),
                value: format!("({}, {}) at t = {} s", significant(p.x_m), significant(p.y_m), significant(p.t_s)),
                allowed: format!(
                    "must be reached at most at miner.drive.max_speed_m_s = {max_end} m/s from the point before \
                     (the miner carries the hose's end); that is {} m/s",
                    significant(speed)
                ),
            });
        }
        previous = *p;
    }
    problems
}

/// The scenario's own values, and what it simulates; every problem at once.
fn check_spec(spec: &ScenarioSpec) -> std::result::Result<ScenarioKind, Vec<Problem>> {
    let mut problems = Vec::new();
    let mut fail = |key: String, value: String, allowed: String| problems.push(Problem { key, value, allowed });

    if !(spec.duration_s > 0.0 && spec.duration_s.is_finite()) {
        fail("duration_s".into(), spec.duration_s.to_string(), "must be a finite number > 0".into());
    }
    if !(spec.sample_interval_s > 0.0 && spec.sample_interval_s.is_finite()) {
        fail("sample_interval_s".into(), spec.sample_interval_s.to_string(), "must be a finite number > 0".into());
    } else if spec.duration_s.is_finite() && spec.sample_interval_s > spec.duration_s {
        fail(
            "sample_interval_s".into(),
            spec.sample_interval_s.to_string(),
            format!("must not exceed duration_s = {}", spec.duration_s),
        );
    }
    if spec.components.is_empty() {
        fail("components".into(), "[]".into(), format!("must be one of the sets {:?}", COMPONENT_SETS));
    }
    let mut known_only = true;
    for (i, c) in spec.components.iter().enumerate() {
        let key = format!("components[{i}]");
        if !KNOWN_COMPONENTS.contains(&c.as_str()) {
            fail(key, format!("\"{c}\""), format!("is not a component; known: {:?}", KNOWN_COMPONENTS));
            known_only = false;
        } else if spec.components[..i].contains(c) {
            fail(key, format!("\"{c}\""), "is listed twice".into());
            known_only = false;
        }
    }
    let mut sorted: Vec<&str> = spec.components.iter().map(String::as_str).collect();
    sorted.sort_unstable();
    let kind = if sorted == ["miner"] {
        Some(ScenarioKind::Miner)
    } else if sorted == ["buffer", "lift_pipe", "ship"] {
        Some(ScenarioKind::Pipeline)
    } else if sorted == ["buffer", "hose", "lift_pipe", "ship"] {
        Some(ScenarioKind::PipelineWithHose)
    } else {
        None
    };
    if kind.is_none() && known_only && !spec.components.is_empty() {
        fail(
            "components".into(),
            format!("{:?}", spec.components),
            format!(
                "must be one of the sets {:?} (the miner coupled to the pipeline runs along a path: deepsea evaluate)",
                COMPONENT_SETS
            ),
        );
    }
    let kind = kind.unwrap_or(ScenarioKind::Miner);
    match (&spec.hose_end, kind) {
        (None, ScenarioKind::PipelineWithHose) => {
            fail("hose_end".into(), "".into(), "is required with \"hose\" in components: [hose_end] x_m, y_m (and optionally height_above_seafloor_m, heading_deg, [[hose_end.track]])".into())
        }
        (Some(_), k) if k != ScenarioKind::PipelineWithHose => {
            fail("hose_end".into(), "".into(), "is only for scenarios with \"hose\" in components".into())
        }
        (Some(end), _) => {
            for (name, v) in [("x_m", end.x_m), ("y_m", end.y_m), ("heading_deg", end.heading_deg)] {
                if !v.is_finite() {
                    fail(format!("hose_end.{name}"), v.to_string(), "must be a finite number".into());
                }
            }
            if !(end.height_above_seafloor_m >= 0.0 && end.height_above_seafloor_m.is_finite()) {
                fail("hose_end.height_above_seafloor_m".into(), end.height_above_seafloor_m.to_string(), "must be a finite height >= 0".into());
            }
            let mut previous = 0.0;
            for (i, p) in end.track.iter().enumerate() {
                if !(p.t_s > previous && p.t_s.is_finite()) {
                    fail(format!("hose_end.track[{i}].t_s"), p.t_s.to_string(), format!("track times must increase from 0, but the previous is {previous}"));
                }
                if !(p.x_m.is_finite() && p.y_m.is_finite()) {
                    fail(format!("hose_end.track[{i}]"), format!("({}, {})", p.x_m, p.y_m), "must be finite coordinates".into());
                }
                previous = p.t_s.max(previous);
            }
        }
        (None, _) => {}
    }
    if let Some(current) = &spec.current {
        let mut previous = f64::NEG_INFINITY;
        for (i, p) in current.profile.iter().enumerate() {
            let key = |k: &str| format!("current.profile[{i}].{k}");
            if !(p.depth_m >= 0.0 && p.depth_m.is_finite()) {
                fail(key("depth_m"), p.depth_m.to_string(), "must be a finite depth >= 0 (positive down)".into());
            } else if p.depth_m <= previous {
                fail(
                    key("depth_m"),
                    p.depth_m.to_string(),
                    format!("depths must increase down the profile, but the previous is {previous}"),
                );
            }
            previous = previous.max(p.depth_m);
            if !(p.speed_m_s >= 0.0 && p.speed_m_s.is_finite()) {
                fail(key("speed_m_s"), p.speed_m_s.to_string(), "must be a finite speed >= 0".into());
            }
            if !(p.direction_deg.abs() <= 360.0) {
                fail(key("direction_deg"), p.direction_deg.to_string(), "must be an angle in [-360, 360] deg".into());
            }
            if p.speed_m_s > 3.0 {
                fail(
                    key("speed_m_s"),
                    p.speed_m_s.to_string(),
                    "must be at most 3 m/s (the strongest ocean currents)".into(),
                );
            }
        }
    }
    if let Some(w) = &spec.waves {
        if let Some(a) = w.heave_amplitude_m {
            if !(a >= 0.0 && a.is_finite()) {
                fail("waves.heave_amplitude_m".into(), a.to_string(), "must be a finite number >= 0".into());
            }
        }
        if let Some(t) = w.heave_period_s {
            if !(t > 0.0 && t.is_finite()) {
                fail("waves.heave_period_s".into(), t.to_string(), "must be a finite number > 0".into());
            }
        }
    }
    for (name, v) in [
        ("initial.x_m", spec.initial.x_m),
        ("initial.y_m", spec.initial.y_m),
        ("initial.yaw_deg", spec.initial.yaw_deg),
        ("initial.ship_x_m", spec.initial.ship_x_m),
        ("initial.ship_y_m", spec.initial.ship_y_m),
    ] {
        if !v.is_finite() {
            fail(name.into(), v.to_string(), "must be a finite number".into());
        } else if name == "initial.yaw_deg" && v.abs() > 360.0 {
            fail(name.into(), v.to_string(), "must be an angle in [-360, 360] deg".into());
        } else if name != "initial.yaw_deg" && v.abs() > 1.0e5 {
            fail(name.into(), v.to_string(), "must be within 100 km of the origin".into());
        }
    }
    let mut previous_t = f64::NEG_INFINITY;
    for (i, c) in spec.controls.iter().enumerate() {
        let key = format!("controls[{i}].t_s");
        if !(c.t_s >= 0.0 && c.t_s.is_finite()) {
            fail(key, c.t_s.to_string(), "must be a finite time >= 0".into());
        } else if c.t_s <= previous_t {
            fail(
                key,
                c.t_s.to_string(),
                format!("controls must be in increasing time order, but controls[{}].t_s = {previous_t}", i - 1),
            );
        } else if spec.duration_s.is_finite() && c.t_s > spec.duration_s {
            fail(key, c.t_s.to_string(), format!("must not be after duration_s = {}", spec.duration_s));
        }
        if c.t_s.is_finite() {
            previous_t = previous_t.max(c.t_s);
        }
        for (side, v, for_kind) in [
            ("left_track_m_s", c.left_track_m_s, ScenarioKind::Miner),
            ("right_track_m_s", c.right_track_m_s, ScenarioKind::Miner),
            ("ship_vx_m_s", c.ship_vx_m_s, ScenarioKind::Pipeline),
            ("ship_vy_m_s", c.ship_vy_m_s, ScenarioKind::Pipeline),
        ] {
            if let Some(v) = v {
                if !v.is_finite() {
                    fail(format!("controls[{i}].{side}"), v.to_string(), "must be a finite speed".into());
                } else if for_kind != kind
                    && !(for_kind == ScenarioKind::Pipeline && kind == ScenarioKind::PipelineWithHose)
                {
                    let needs = if for_kind == ScenarioKind::Miner { "the miner" } else { "the ship" };
                    fail(
                        format!("controls[{i}].{side}"),
                        v.to_string(),
                        format!("commands {needs}, which is not in components"),
                    );
                }
            }
        }
    }
    if problems.is_empty() {
        Ok(kind)
    } else {
        Err(problems)
    }
}

/// The piecewise-constant commands, each refused if it asks a drive for more than its limit.
fn command_schedule(
    spec: &ScenarioSpec,
    system: &SystemConfig,
) -> std::result::Result<Vec<(f64, [f64; 4])>, Vec<Problem>> {
    // Commands beyond a drive's limit would be clipped; a scenario says what it means, so refuse them.
    let max_track = system.miner.drive.max_speed_m_s;
    let max_ship = system.ship.max_speed_m_s;
    let mut problems = Vec::new();
    let mut schedule = Vec::with_capacity(spec.controls.len());
    let mut command = [0.0; 4];
    for (i, c) in spec.controls.iter().enumerate() {
        let values = [c.left_track_m_s, c.right_track_m_s, c.ship_vx_m_s, c.ship_vy_m_s];
        let names = ["left_track_m_s", "right_track_m_s", "ship_vx_m_s", "ship_vy_m_s"];
        for (k, v) in values.iter().enumerate() {
            if let Some(v) = v {
                command[k] = *v;
                if k < 2 && v.abs() > max_track {
                    problems.push(Problem {
                        key: format!("controls[{i}].{}", names[k]),
                        value: v.to_string(),
                        allowed: format!("must be within ±miner.drive.max_speed_m_s = {max_track}"),
                    });
                }
            }
        }
        let ship_speed = command[2].hypot(command[3]);
        if ship_speed > max_ship {
            problems.push(Problem {
                key: format!("controls[{i}].ship_vx_m_s"),
                value: format!("{} (with ship_vy_m_s = {}: {ship_speed} m/s)", command[2], command[3]),
                allowed: format!("the ship's speed must not exceed ship.max_speed_m_s = {max_ship}"),
            });
        }
        schedule.push((c.t_s, command));
    }
    if problems.is_empty() {
        Ok(schedule)
    } else {
        Err(problems)
    }
}

impl ScenarioSpec {
    pub fn from_toml_str(text: &str, source_name: &str) -> std::result::Result<Self, ConfigError> {
        deserialize(toml::Value::Table(parse_table(text, source_name)?), source_name)
    }

    /// The overrides as dotted keys, nested tables flattened, then what [waves] sets.
    pub fn dotted_overrides(&self) -> Vec<Override> {
        let mut out = flatten_dotted(&self.overrides);
        // [waves] sets the ship's heave like an override would.
        if let Some(w) = &self.waves {
            if let Some(a) = w.heave_amplitude_m {
                out.push(("ship.heave_amplitude_m".into(), toml::Value::Float(a)));
            }
            if let Some(t) = w.heave_period_s {
                out.push(("ship.heave_period_s".into(), toml::Value::Float(t)));
            }
        }
        out
    }
}
