//! Scripted scenarios: a system, the components to simulate, piecewise-constant commands, and the
//! time series they produce. `deepsea simulate` and `deepsea_gym.simulate` are thin fronts of this.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::config::SystemConfig;
use crate::math::tilt_from_vertical_deg;
use crate::io::toml::{deserialize, flatten_dotted, parse_table, read_text};
use crate::io::{find_config_dir, load_system, resolve_system_path, Override};
use crate::error::{ConfigError, Error, Problem, Result};
use crate::physics::miner::{Miner, LEFT, RIGHT};
use crate::physics::terrain::Seafloor;

/// Components a scenario may name, and those this version simulates.
pub const KNOWN_COMPONENTS: [&str; 5] = ["miner", "ship", "lift_pipe", "buffer", "hose"];
pub const IMPLEMENTED_COMPONENTS: [&str; 5] = ["miner", "ship", "lift_pipe", "buffer", "hose"];
/// The component sets a scenario may simulate together.
pub const COMPONENT_SETS: [&[&str]; 3] = [&["miner"], &["ship", "lift_pipe", "buffer"], &["ship", "lift_pipe", "buffer", "hose"]];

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
                let heading = if (b.x_m - a.x_m).hypot(b.y_m - a.y_m) > 1e-9 { (b.y_m - a.y_m).atan2(b.x_m - a.x_m) } else { fixed.1 };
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
    pub profile: Vec<crate::physics::ocean::CurrentPoint>,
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
    pub current: crate::physics::ocean::CurrentProfile,
}

/// Element loads over time, each array of length rows × 2 × elements_per_track (row, track, element).
#[derive(Debug, Clone, Default)]
pub struct ElementRecord {
    pub elements_per_track: usize,
    pub s_m: Vec<f64>,
    pub sinkage_m: Vec<f64>,
    pub normal_n: Vec<f64>,
    pub longitudinal_n: Vec<f64>,
    pub lateral_n: Vec<f64>,
    pub grouser_n: Vec<f64>,
    pub side_bulldozing_n: Vec<f64>,
}

/// A run's output: named columns, one row per sample.
#[derive(Debug, Clone)]
pub struct RunOutput {
    pub columns: Vec<&'static str>,
    pub rows: usize,
    /// Row-major, rows × columns.
    pub data: Vec<f64>,
    pub elements: Option<ElementRecord>,
    /// Pipeline runs: the chain's joint points (the top of each body, then the last body's bottom) at
    /// every sample, rows × points × 3 (x, y, z), m.
    pub pipe_shape_m: Option<(usize, Vec<f64>)>,
    /// {"scenario": …, "system": …, "system_file": …, "dt_s": …} as JSON text.
    pub resolved_json: String,
}

impl RunOutput {
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let c = self.columns.iter().position(|n| *n == name)?;
        Some((0..self.rows).map(|r| self.data[r * self.columns.len() + c]).collect())
    }
}

pub const COLUMNS: [&str; 29] = [
    "t",
    "miner_x",
    "miner_y",
    "miner_z",
    "miner_roll_deg",
    "miner_pitch_deg",
    "miner_yaw_deg",
    "miner_u",
    "miner_v",
    "miner_w",
    "miner_yaw_rate_deg_s",
    "miner_sinkage",
    "slip_left",
    "slip_right",
    "track_speed_left",
    "track_speed_right",
    "track_command_left",
    "track_command_right",
    "thrust_left",
    "thrust_right",
    "resistance_total",
    "load_left",
    "load_right",
    "drag_long",
    "elements_in_contact",
    "command_clipped",
    "solver_iterations_max",
    "solver_substeps_max",
    "solver_unconverged_steps",
];

impl ScenarioSpec {
    pub fn from_toml_str(text: &str, source_name: &str) -> std::result::Result<Self, ConfigError> {
        deserialize(toml::Value::Table(parse_table(text, source_name)?), source_name)
    }

    pub fn from_json_str(text: &str, source_name: &str) -> std::result::Result<Self, ConfigError> {
        // Through a JSON value so errors carry key paths, not positions in text the caller never wrote.
        let value: serde_json::Value = serde_json::from_str(text).map_err(|e| {
            ConfigError::single(source_name, "(scenario)", "", format!("is not a valid scenario table: {e}"))
        })?;
        deserialize(value, source_name)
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

/// Reads, checks and binds a scenario file.
pub fn prepare_file(path: &Path, config_dir: Option<&Path>) -> Result<PreparedScenario> {
    let source_name = path.display().to_string();
    let text = read_text(path, "scenario")?;
    let spec = ScenarioSpec::from_toml_str(&text, &source_name)?;
    let base = path.parent().map(Path::to_path_buf).unwrap_or_else(|| PathBuf::from("."));
    prepare(spec, &source_name, &base, config_dir)
}

/// Checks a scenario and binds it to its system; `base_dir` resolves relative system paths.
pub fn prepare(spec: ScenarioSpec, source_name: &str, base_dir: &Path, config_dir: Option<&Path>) -> Result<PreparedScenario> {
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
            format!("must be one of the sets {:?} (coupling the miner to the pipeline comes later)", COMPONENT_SETS),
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
                fail(key("depth_m"), p.depth_m.to_string(), format!("depths must increase down the profile, but the previous is {previous}"));
            }
            previous = previous.max(p.depth_m);
            if !(p.speed_m_s >= 0.0 && p.speed_m_s.is_finite()) {
                fail(key("speed_m_s"), p.speed_m_s.to_string(), "must be a finite speed >= 0".into());
            }
            if !p.direction_deg.is_finite() {
                fail(key("direction_deg"), p.direction_deg.to_string(), "must be a finite angle".into());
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
                } else if for_kind != kind && !(for_kind == ScenarioKind::Pipeline && kind == ScenarioKind::PipelineWithHose) {
                    let needs = if for_kind == ScenarioKind::Miner { "the miner" } else { "the ship" };
                    fail(format!("controls[{i}].{side}"), v.to_string(), format!("commands {needs}, which is not in components"));
                }
            }
        }
    }
    if !problems.is_empty() {
        return Err(ConfigError { source_name: source_name.to_string(), problems }.into());
    }

    let config_dir = find_config_dir(config_dir, base_dir);
    let system_path = resolve_system_path(&spec.system, base_dir, config_dir.as_deref())
        .map_err(|allowed| ConfigError::single(source_name, "system", format!("\"{}\"", spec.system), allowed))?;
    let system = load_system(&system_path, &spec.dotted_overrides(), source_name)?;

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
    if !problems.is_empty() {
        return Err(ConfigError { source_name: source_name.to_string(), problems }.into());
    }

    let base_dt = match kind {
        ScenarioKind::Miner => system.solver.dt_s,
        ScenarioKind::Pipeline | ScenarioKind::PipelineWithHose => system.solver.pipe_dt_s,
    };
    let steps_per_sample = (spec.sample_interval_s / base_dt - 1e-9).ceil().max(1.0) as usize;
    let dt_s = spec.sample_interval_s / steps_per_sample as f64;
    let samples = (spec.duration_s / spec.sample_interval_s + 1e-9).floor() as usize + 1;
    let current = spec.current.as_ref().map(|c| crate::physics::ocean::CurrentProfile::new(&c.profile)).unwrap_or_default();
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

impl PreparedScenario {
    /// Commands (left track, right track, ship vx, ship vy) in force at time `t_s`.
    pub fn command_at(&self, t_s: f64) -> [f64; 4] {
        // A control takes effect from the first step that starts at or after its time.
        let tolerance = 1e-9 * self.dt_s;
        self.schedule.iter().take_while(|(t, _)| *t <= t_s + tolerance).last().map(|(_, c)| *c).unwrap_or([0.0; 4])
    }

    pub fn resolved_json(&self) -> String {
        serde_json::json!({
            "scenario": self.spec,
            "scenario_source": self.source_name,
            "system_file": self.system_path.display().to_string(),
            "system": self.system,
            "dt_s": self.dt_s,
        })
        .to_string()
    }

    /// Runs the scenario; `record_elements` keeps every (miner) element's loads at every sample.
    pub fn run(&self, record_elements: bool) -> Result<RunOutput> {
        match self.kind {
            ScenarioKind::Miner => self.run_miner(record_elements),
            ScenarioKind::Pipeline | ScenarioKind::PipelineWithHose => self.run_pipeline(),
        }
    }

    fn run_pipeline(&self) -> Result<RunOutput> {
        use crate::physics::pipe::{static_pipeline, Integrator};
        use crate::physics::ship::Ship;
        let mut ship = Ship::new(&self.system.ship, self.spec.initial.ship_x_m, self.spec.initial.ship_y_m);
        let (top, _) = ship.hang_off(0.0);
        let hose_end = self.spec.hose_end.as_ref().filter(|_| self.kind == ScenarioKind::PipelineWithHose);
        let floor_z = -self.system.water.depth_m;
        let anchor_at = |t: f64| {
            hose_end.map(|end| {
                let ([x, y], heading) = end.at(t);
                (nalgebra::Vector3::new(x, y, floor_z + end.height_above_seafloor_m), heading)
            })
        };
        let (mut chain, layout) = static_pipeline(&self.system, top, self.current.clone(), anchor_at(0.0).map(|(p, _)| p))
            .map_err(|e| Error::Simulation(format!("{}: initial static shape: {e}", self.source_name)))?;
        let columns: Vec<&'static str> =
            if hose_end.is_some() { PIPELINE_COLUMNS.iter().chain(HOSE_COLUMNS.iter()).copied().collect() } else { PIPELINE_COLUMNS.to_vec() };
        let integrator = Integrator::from_solver(&self.system.solver);
        let mut data = Vec::with_capacity(self.samples * columns.len());
        let mut shape = Vec::with_capacity(self.samples * (chain.len() + 1) * 3);
        let mut t = 0.0;
        for sample in 0..self.samples {
            let command = self.command_at(t);
            let joints = chain.joint_forces();
            record_pipeline_row(&chain, &layout, &ship, &joints, t, command, &mut data);
            if let Some((_, heading)) = anchor_at(t) {
                record_hose_row(&chain, &layout, &joints, heading, &mut data);
            }
            chain.joint_points().for_each(|p| shape.extend_from_slice(p.as_slice()));
            if sample + 1 == self.samples {
                break;
            }
            for k in 0..self.steps_per_sample {
                let step_start = (sample * self.steps_per_sample + k) as f64 * self.dt_s;
                let c = self.command_at(step_start);
                ship.advance([c[2], c[3]], self.dt_s);
                let step_end = step_start + self.dt_s;
                let (p, v) = ship.hang_off(step_end);
                chain.top.point_m = p;
                chain.top.velocity_m_s = v;
                if let (Some((end, _)), Some((start, _))) = (anchor_at(step_end), anchor_at(step_start)) {
                    if let Some(b) = chain.bottom.as_mut() {
                        b.point_m = end;
                        b.velocity_m_s = (end - start) / self.dt_s;
                    }
                }
                chain
                    .step(self.dt_s, integrator)
                    .map_err(|e| Error::Simulation(format!("{}: at t = {step_start:.3} s: {e}", self.source_name)))?;
            }
            t = ((sample + 1) * self.steps_per_sample) as f64 * self.dt_s;
        }
        Ok(RunOutput {
            columns,
            rows: self.samples,
            data,
            elements: None,
            pipe_shape_m: Some((chain.len() + 1, shape)),
            resolved_json: self.resolved_json(),
        })
    }

    fn run_miner(&self, record_elements: bool) -> Result<RunOutput> {
        let floor = Seafloor::flat_at_depth(self.system.water.depth_m);
        let mut miner = Miner::new(&self.system);
        miner.place_at_rest(&floor, self.spec.initial.x_m, self.spec.initial.y_m, self.spec.initial.yaw_deg.to_radians());
        let ncol = COLUMNS.len();
        let mut data = Vec::with_capacity(self.samples * ncol);
        let mut elements = record_elements.then(|| ElementRecord {
            elements_per_track: miner.params.elements_per_track,
            ..Default::default()
        });
        let mut yaw_unwrapped = self.spec.initial.yaw_deg.to_radians();
        let mut since_last_row = crate::physics::miner::StepTally::default();
        let mut t = 0.0;
        for sample in 0..self.samples {
            let c = self.command_at(t);
            let command = [c[0], c[1]];
            let (_, _, yaw) = miner.state.orientation.euler_angles();
            yaw_unwrapped += crate::math::wrap_angle_rad(yaw - yaw_unwrapped);
            record_row(&miner, t, command, yaw_unwrapped, &since_last_row, &mut data);
            since_last_row = crate::physics::miner::StepTally::default();
            if let Some(rec) = elements.as_mut() {
                record_elements_row(&miner, rec);
            }
            if sample + 1 == self.samples {
                break;
            }
            for k in 0..self.steps_per_sample {
                let step_start = (sample * self.steps_per_sample + k) as f64 * self.dt_s;
                let c = self.command_at(step_start);
                let info = miner
                    .step(&floor, [c[0], c[1]], self.dt_s)
                    .map_err(|e| Error::Simulation(format!("{}: at t = {step_start:.3} s: {e}", self.source_name)))?;
                since_last_row.add(&info);
            }
            t = ((sample + 1) * self.steps_per_sample) as f64 * self.dt_s;
        }
        Ok(RunOutput { columns: COLUMNS.to_vec(), rows: self.samples, data, elements, pipe_shape_m: None, resolved_json: self.resolved_json() })
    }
}

pub const PIPELINE_COLUMNS: [&str; 14] = [
    "t",
    "ship_x",
    "ship_y",
    "ship_z",
    "ship_vx",
    "ship_vy",
    "ship_command_vx",
    "ship_command_vy",
    "buffer_x",
    "buffer_y",
    "buffer_z",
    "lift_deflection_deg",
    "lift_max_tilt_deg",
    "lift_top_tension",
];

/// Columns a pipeline scenario with the hose adds.
pub const HOSE_COLUMNS: [&str; 4] = ["hose_top_tension", "hose_force_long", "hose_force_lat", "hose_force_vert"];

fn record_hose_row(
    chain: &crate::physics::pipe::Chain,
    layout: &crate::physics::pipe::PipelineLayout,
    joints: &crate::physics::pipe::JointForces,
    heading_rad: f64,
    data: &mut Vec<f64>,
) {
    let on_anchor = joints.bottom_on_anchor_n;
    let (c, s) = (heading_rad.cos(), heading_rad.sin());
    data.extend_from_slice(&[
        chain.connector_force_n(layout.buffer_index).norm(),
        c * on_anchor.x + s * on_anchor.y,
        -s * on_anchor.x + c * on_anchor.y,
        on_anchor.z,
    ]);
}

pub(crate) fn record_pipeline_row(
    chain: &crate::physics::pipe::Chain,
    layout: &crate::physics::pipe::PipelineLayout,
    ship: &crate::physics::ship::Ship,
    joints: &crate::physics::pipe::JointForces,
    t: f64,
    command: [f64; 4],
    data: &mut Vec<f64>,
) {
    let (hang_off, _) = ship.hang_off(t);
    let buffer = chain.state.position_m[layout.buffer_index];
    let max_tilt = (0..layout.lift_elements)
        .map(|i| tilt_from_vertical_deg(chain.bottom_point(i) - chain.top_point(i)))
        .fold(0.0, f64::max);
    let row = [
        t,
        hang_off.x,
        hang_off.y,
        hang_off.z,
        ship.velocity_m_s[0],
        ship.velocity_m_s[1],
        command[2],
        command[3],
        buffer.x,
        buffer.y,
        buffer.z,
        chain.lift_deflection_deg(layout),
        max_tilt,
        joints.top_on_ship_n.norm(),
    ];
    data.extend_from_slice(&row);
}

pub(crate) fn record_row(miner: &Miner, t: f64, command: [f64; 2], yaw_unwrapped: f64, tally: &crate::physics::miner::StepTally, data: &mut Vec<f64>) {
    let s = &miner.state;
    let loads = miner.loads();
    let rotation = s.orientation.to_rotation_matrix();
    let body_velocity = rotation.inverse() * s.velocity_m_s;
    let world_rate = rotation * s.angular_velocity_rad_s;
    let (roll, pitch, _) = s.orientation.euler_angles();
    let row = [
        t,
        s.position_m.x,
        s.position_m.y,
        s.position_m.z,
        roll.to_degrees(),
        pitch.to_degrees(),
        yaw_unwrapped.to_degrees(),
        body_velocity.x,
        body_velocity.y,
        body_velocity.z,
        world_rate.z.to_degrees(),
        loads.mean_sinkage_m,
        loads.tracks[LEFT].slip,
        loads.tracks[RIGHT].slip,
        s.track_speed_m_s[LEFT],
        s.track_speed_m_s[RIGHT],
        command[LEFT],
        command[RIGHT],
        loads.tracks[LEFT].thrust_n,
        loads.tracks[RIGHT].thrust_n,
        loads.resistance_total_n,
        loads.tracks[LEFT].load_n,
        loads.tracks[RIGHT].load_n,
        loads.drag_body_n.x,
        loads.elements_in_contact as f64,
        if tally.clipped { 1.0 } else { 0.0 },
        tally.iterations_max as f64,
        tally.substeps_max as f64,
        tally.unconverged as f64,
    ];
    debug_assert_eq!(row.len(), COLUMNS.len());
    data.extend_from_slice(&row);
}

fn record_elements_row(miner: &Miner, rec: &mut ElementRecord) {
    for e in &miner.loads().elements {
        rec.s_m.push(e.s_m);
        rec.sinkage_m.push(e.sinkage_m);
        rec.normal_n.push(e.normal_n);
        rec.longitudinal_n.push(e.longitudinal_n);
        rec.lateral_n.push(e.lateral_n);
        rec.grouser_n.push(e.grouser_n);
        rec.side_bulldozing_n.push(e.side_bulldozing_n);
    }
}
