//! `deepsea evaluate`: the coupled system driven along a mining path by the baseline controller until the
//! path is done, a limit is broken or the time cap passes; its time series, its summary and the paper's
//! reported values beside ours (docs/model.md#results-reported-by-the-paper).

use std::path::PathBuf;

use serde_json::{json, Value};

use crate::error::{ConfigError, Error, Result};
use crate::io::columns::{check_output_size, coupled_columns, record_coupled_row, record_coupled_shape, RunOutput};
use crate::io::env::resolve_path;
use crate::io::{load_system, system_file, working_dir, Override};
use crate::physics::CurrentProfile;
use crate::system::{Episode, Status};

#[derive(Debug, Clone)]
pub struct EvaluateRequest {
    pub path: String,
    pub seed: u64,
    /// A system name in configs/system/ or a file.
    pub system: String,
    pub overrides: Vec<Override>,
    pub config_dir: Option<PathBuf>,
    pub sample_interval_s: f64,
}

impl Default for EvaluateRequest {
    fn default() -> Self {
        EvaluateRequest {
            path: "I".into(),
            seed: 0,
            system: "paper".into(),
            overrides: Vec::new(),
            config_dir: None,
            sample_interval_s: 1.0,
        }
    }
}

pub struct Evaluation {
    pub output: RunOutput,
    pub summary: Value,
    /// What stays fixed through the run, for frames and replays: see [`scene`].
    pub scene: Value,
}

/// Samples of the path a frame or replay draws.
pub const PATH_DRAW_INTERVALS: usize = 200;

/// The run's fixed scenery, for a video or replay of its samples: the path (sampled, m) and its length,
/// the seafloor's height, where the buffer sits in the pipe's joint points, the deflection limit, the
/// miner's size (length, width) and tracks (width, centre-line spacing), m, and the RL reward's hose-force
/// band (`hose_band_n`, from `env/mining.toml` beside the system's configs; null without one) that the
/// frames show the forces against.
pub fn scene(episode: &Episode, config: &crate::config::SystemConfig, config_dir: Option<&std::path::Path>) -> Value {
    let m = &config.miner;
    let band = config_dir
        .map(|d| d.join("env").join("mining.toml"))
        .filter(|f| f.is_file())
        .and_then(|f| crate::io::env::load_env_config(&f, &[], None, None).ok())
        .map(
            |env| json!({"long_n": env.hose_band.long_n, "lat_n": env.hose_band.lat_n, "vert_n": env.hose_band.vert_n}),
        );
    json!({
        "hose_band_n": band,
        "path_xy_m": episode.path.sampled_xy(PATH_DRAW_INTERVALS),
        "path_length_m": episode.path.length_m,
        "seafloor_z_m": episode.system.floor.height_m,
        "buffer_index": episode.system.layout.buffer_index,
        "lift_deflection_limit_deg": episode.monitor.config.lift_deflection_max_deg,
        "miner_size_m": [m.length_m, m.width_m],
        "miner_tracks_m": [m.track_width_m, m.track_spacing_m],
    })
}

/// The paper's reported values (docs/model.md#results-reported-by-the-paper, the paper's Figs. 14 and 15) and
/// our summary's key for each.
const PAPER: [(&str, &str, f64, &str); 6] = [
    ("hose force on the miner, longitudinal, min", "hose_force_long_min_n", -5000.0, "N"),
    ("hose force on the miner, longitudinal, max", "hose_force_long_max_n", 10000.0, "N"),
    ("hose force on the miner, lateral, |max|", "hose_force_lat_absmax_n", 5000.0, "N"),
    ("hose force on the miner, vertical, mean", "hose_force_vert_mean_n", 17500.0, "N"),
    ("lift-pipe deflection, max on the first straight", "lift_deflection_max_first_straight_deg", 2.7, "deg"),
    ("lift-pipe deflection, max from the first turn on", "lift_deflection_max_from_first_turn_deg", 1.3, "deg"),
];

/// How far a run has got, for progress displays.
#[derive(Debug, Clone, Copy)]
pub struct Progress {
    pub time_s: f64,
    pub path_s_m: f64,
    pub path_length_m: f64,
}

pub fn evaluate(request: &EvaluateRequest) -> Result<Evaluation> {
    evaluate_with_progress(request, &mut |_| true)
}

/// [`evaluate`], telling `progress` at every recorded sample how far it got; the run stops early (an
/// error) when `progress` returns false (a Ctrl-C in the caller, say).
pub fn evaluate_with_progress(
    request: &EvaluateRequest,
    progress: &mut dyn FnMut(Progress) -> bool,
) -> Result<Evaluation> {
    if !(request.sample_interval_s > 0.0 && request.sample_interval_s.is_finite()) {
        return Err(ConfigError::single(
            "<evaluate>",
            "sample_interval_s",
            request.sample_interval_s.to_string(),
            "must be a finite number > 0",
        )
        .into());
    }
    let (system_path, config_dir) =
        system_file(&request.system, &working_dir(), request.config_dir.as_deref(), "<evaluate>")?;
    let config = load_system(&system_path, &request.overrides, "<evaluate overrides>")?;
    let path = resolve_path(&request.path, request.seed, config_dir.as_deref())?;
    let mut episode = Episode::new(&config, path, CurrentProfile::still())
        .map_err(|e| Error::Simulation(format!("evaluate {}: initial static shape: {e}", request.path)))?;
    let dt = episode.system.dt_s();
    let steps_per_sample = (request.sample_interval_s / dt - 1e-9).ceil().max(1.0) as usize;

    let columns = coupled_columns();
    let modules_per_sample = episode.system.chain.attachment_points().count();
    let rows_at_most = (config.limits.time_cap_s / (steps_per_sample as f64 * dt)).floor() + 2.0;
    check_output_size(
        "<evaluate>",
        rows_at_most,
        columns.len() + (episode.system.chain.len() + 1 + modules_per_sample) * 3,
        ("limits.time_cap_s", config.limits.time_cap_s),
        ("sample_interval_s", request.sample_interval_s),
    )?;
    let mut data = Vec::new();
    let mut shape = Vec::new();
    let mut modules = Vec::new();
    let points = episode.system.chain.len() + 1;
    let mut rows = 0;
    let mut step = 0usize;
    loop {
        if step.is_multiple_of(steps_per_sample) || !episode.is_running() {
            record_coupled_row(&episode, &mut data);
            record_coupled_shape(&episode, &mut shape, &mut modules);
            rows += 1;
            let at = Progress {
                time_s: episode.system.elapsed_s(),
                path_s_m: episode.s_reached_m,
                path_length_m: episode.path.length_m,
            };
            if !progress(at) {
                return Err(Error::Simulation(format!(
                    "evaluate {}: stopped by the caller at t = {:.1} s",
                    request.path, at.time_s
                )));
            }
        }
        if !episode.is_running() {
            break;
        }
        let command = episode.baseline_command();
        // A failed step is kept in the summary (status "failed"), not raised: the rows so far are the
        // evidence of what went wrong.
        if episode.step(command).is_err() {
            record_coupled_row(&episode, &mut data);
            record_coupled_shape(&episode, &mut shape, &mut modules);
            rows += 1;
            break;
        }
        step += 1;
    }
    debug_assert_eq!(data.len(), rows * columns.len());

    let mut summary = episode_summary(&episode);
    let extra = json!({
        "path_argument": request.path,
        "seed": request.seed,
        "controller": "baseline",
        "system_file": system_path.display().to_string(),
    });
    if let (Value::Object(m), Value::Object(x)) = (&mut summary, extra) {
        m.extend(x);
    }
    let resolved_json = json!({
        "system": config,
        "system_file": system_path.display().to_string(),
        "path": request.path,
        "seed": request.seed,
        "element_lengths_m": crate::run::element_lengths_json(&config),
    })
    .to_string();
    Ok(Evaluation {
        output: RunOutput {
            columns,
            rows,
            data,
            elements: None,
            pipe_shape_m: Some((points, shape)),
            pipe_modules_m: Some((modules_per_sample, modules)),
            resolved_json,
        },
        scene: scene(&episode, &config, config_dir.as_deref()),
        summary,
    })
}

/// The summary of a run (its status and statistics over every pipeline step, its limit violations, and
/// the paper's values beside ours), as `summary.json` holds it.
pub fn episode_summary(episode: &Episode) -> Value {
    let st = &episode.stats;
    let mean = st.hose_force_mean_n();
    let ours = |key: &str| -> f64 {
        match key {
            "hose_force_long_min_n" => st.hose_force_min_n[0],
            "hose_force_long_max_n" => st.hose_force_max_n[0],
            "hose_force_lat_absmax_n" => st.hose_force_min_n[1].abs().max(st.hose_force_max_n[1].abs()),
            "hose_force_vert_mean_n" => mean[2],
            "lift_deflection_max_first_straight_deg" => st.lift_deflection_max_first_straight_deg,
            "lift_deflection_max_from_first_turn_deg" => st.lift_deflection_max_from_first_turn_deg,
            _ => unreachable!("every PAPER key is listed"),
        }
    };
    let comparison: Vec<Value> = PAPER
        .iter()
        .map(|(quantity, key, paper, unit)| {
            let v = ours(key);
            json!({"quantity": quantity, "key": key, "unit": unit, "paper": paper, "ours": v, "difference": v - paper})
        })
        .collect();
    let violations: Vec<Value> = episode
        .violations
        .iter()
        .map(|v| json!({"limit": v.limit, "time_s": v.time_s, "value": v.value, "allowed": v.allowed}))
        .collect();
    let failure = match &episode.status {
        Status::Failed(m) => Value::String(m.clone()),
        _ => Value::Null,
    };
    json!({
        "path": episode.path.name,
        "status": episode.status.name(),
        "failure": failure,
        "path_completed": episode.status == Status::Completed,
        "time_s": episode.system.elapsed_s(),
        "path_length_m": episode.path.length_m,
        "path_s_reached_m": episode.s_reached_m,
        "cross_track_rms_m": st.cross_track_rms_m(),
        "cross_track_max_m": st.cross_track_max_m,
        "lift_deflection_max_deg": st.lift_deflection_max_deg,
        "lift_deflection_max_first_straight_deg": st.lift_deflection_max_first_straight_deg,
        "lift_deflection_max_from_first_turn_deg": st.lift_deflection_max_from_first_turn_deg,
        "hose_force_long_min_n": st.hose_force_min_n[0],
        "hose_force_long_max_n": st.hose_force_max_n[0],
        "hose_force_lat_absmax_n": ours("hose_force_lat_absmax_n"),
        "hose_force_vert_mean_n": mean[2],
        "hose_force_vert_min_n": st.hose_force_min_n[2],
        "hose_force_vert_max_n": st.hose_force_max_n[2],
        "hose_max_tension_n": st.hose_max_tension_n,
        "lift_top_tension_min_n": st.lift_top_tension_min_n,
        "lift_top_tension_max_n": st.lift_top_tension_max_n,
        "buffer_clearance_min_m": st.buffer_clearance_min_m,
        "miner_unconverged_steps": st.miner_unconverged_steps,
        "miner_commands_clipped_steps": st.miner_commands_clipped,
        "limit_violations": violations,
        "paper_comparison": comparison,
        "lift_deflection_limit_deg": episode.monitor.config.lift_deflection_max_deg,
        "frames": "hose_force_* is the hose's force on the miner in the miner's body frame: long +forward, lat +left, vert +up. The paper does not state its sign convention.",
        "pipe_dt_s": episode.system.dt_s(),
    })
}
