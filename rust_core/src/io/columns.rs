//! The output columns of scenario and evaluate runs, and the rows that fill them: one name per column,
//! units in the name, in the order the row builders write them.

use crate::math::tilt_from_vertical_deg;
use crate::physics::{Miner, LEFT, RIGHT};
use crate::system::Episode;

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

/// The most a run's samples may take in memory, bytes: a run asks for its whole output at the start, and a
/// mistyped duration or sample interval asked for hundreds of gigabytes and aborted the process. A
/// streamed run ([`crate::run::scenario`]'s `stream`, `deepsea simulate`) holds one chunk and is not
/// bound by it.
pub const MAX_OUTPUT_BYTES: f64 = 2.0 * 1024.0 * 1024.0 * 1024.0;

/// The most samples any run may have, streamed or not: far past any disk (a terabyte of numbers at the
/// narrowest row), and a count that is still exact when cast (1e308 s wrapped to 0 samples).
pub const MAX_SAMPLES: f64 = 1e12;

/// Refuses, before anything is allocated, a run whose `samples` of `values_per_sample` numbers would
/// take more than [`MAX_OUTPUT_BYTES`]; the error names both inputs that set the count.
pub fn check_output_size(
    source: &str,
    samples: f64,
    values_per_sample: usize,
    duration: (&str, f64),
    interval: (&str, f64),
) -> std::result::Result<(), crate::error::ConfigError> {
    let bytes = samples * values_per_sample as f64 * 8.0;
    if bytes.is_finite() && bytes <= MAX_OUTPUT_BYTES {
        return Ok(());
    }
    Err(too_many_samples(
        source,
        duration,
        interval,
        format!(
            "{samples:.3e} samples of {values_per_sample} values, {bytes:.3e} bytes: at most {:.0} GiB of samples in memory",
            MAX_OUTPUT_BYTES / 1024f64.powi(3)
        ),
    ))
}

/// Refuses a run of more than [`MAX_SAMPLES`] samples, however they are kept.
pub fn check_sample_count(
    source: &str,
    samples: f64,
    duration: (&str, f64),
    interval: (&str, f64),
) -> std::result::Result<(), crate::error::ConfigError> {
    if samples.is_finite() && samples <= MAX_SAMPLES {
        return Ok(());
    }
    Err(too_many_samples(source, duration, interval, format!("{samples:.3e} samples: at most {MAX_SAMPLES:e}")))
}

fn too_many_samples(
    source: &str,
    duration: (&str, f64),
    interval: (&str, f64),
    count: String,
) -> crate::error::ConfigError {
    // 1e308 spelled out is 309 digits.
    let shown = |v: f64| if v.abs() >= 1e15 || (v != 0.0 && v.abs() < 1e-6) { format!("{v:e}") } else { v.to_string() };
    crate::error::ConfigError::single(
        source,
        duration.0,
        shown(duration.1),
        format!(
            "with {} = {} s that is {count}; shorten {} or lengthen {}",
            interval.0,
            shown(interval.1),
            duration.0,
            interval.0
        ),
    )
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
    /// Coupled runs: the buoyancy modules' points at every sample, rows × modules × 3, m.
    pub pipe_modules_m: Option<(usize, Vec<f64>)>,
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
    "t_s",
    "miner_x_m",
    "miner_y_m",
    "miner_z_m",
    "miner_roll_deg",
    "miner_pitch_deg",
    "miner_yaw_deg",
    "miner_u_m_s",
    "miner_v_m_s",
    "miner_w_m_s",
    "miner_yaw_rate_deg_s",
    "miner_sinkage_m",
    "slip_left",
    "slip_right",
    "track_speed_left_m_s",
    "track_speed_right_m_s",
    "track_command_left_m_s",
    "track_command_right_m_s",
    "thrust_left_n",
    "thrust_right_n",
    "resistance_total_n",
    "load_left_n",
    "load_right_n",
    "drag_long_n",
    "elements_in_contact",
    "command_clipped",
    "solver_iterations_max",
    "solver_substeps_max",
    "solver_unconverged_steps",
];

pub const PIPELINE_COLUMNS: [&str; 14] = [
    "t_s",
    "ship_x_m",
    "ship_y_m",
    "ship_z_m",
    "ship_vx_m_s",
    "ship_vy_m_s",
    "ship_command_vx_m_s",
    "ship_command_vy_m_s",
    "buffer_x_m",
    "buffer_y_m",
    "buffer_z_m",
    "lift_deflection_deg",
    "lift_max_tilt_deg",
    "lift_top_tension_n",
];

/// Columns a pipeline scenario with the hose adds.
pub const HOSE_COLUMNS: [&str; 4] =
    ["hose_top_tension_n", "hose_force_long_n", "hose_force_lat_n", "hose_force_vert_n"];

pub(crate) fn record_hose_row(
    chain: &crate::physics::Chain,
    layout: &crate::physics::PipelineLayout,
    joints: &crate::physics::JointForces,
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
    chain: &crate::physics::Chain,
    layout: &crate::physics::PipelineLayout,
    ship: &crate::physics::Ship,
    joints: &crate::physics::JointForces,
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

pub(crate) fn record_row(
    miner: &Miner,
    t: f64,
    command: [f64; 2],
    yaw_unwrapped: f64,
    tally: &crate::physics::StepTally,
    data: &mut Vec<f64>,
) {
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

pub(crate) fn record_elements_row(miner: &Miner, rec: &mut ElementRecord) {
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

/// Columns the coupled run adds after the miner's, the pipeline's and the hose's.
pub const PATH_COLUMNS: [&str; 8] = [
    "path_s_m",
    "cross_track_m",
    "heading_error_deg",
    "hose_max_tension_n",
    "hose_stretch_fraction",
    "buffer_clearance_m",
    "lift_deflection_limit_fraction",
    "limits_broken",
];

/// Every column of a coupled run: the miner's, then the pipeline's (without its repeated `t`), the
/// hose's (force on the miner in the miner's body frame), then the path's.
pub fn coupled_columns() -> Vec<&'static str> {
    COLUMNS
        .iter()
        .chain(&PIPELINE_COLUMNS[1..])
        .chain(HOSE_COLUMNS.iter())
        .chain(PATH_COLUMNS.iter())
        .copied()
        .collect()
}

pub(crate) fn record_coupled_shape(e: &Episode, shape: &mut Vec<f64>, modules: &mut Vec<f64>) {
    e.system.chain.joint_points().for_each(|p| shape.extend_from_slice(p.as_slice()));
    e.system.chain.attachment_points().for_each(|p| modules.extend_from_slice(p.as_slice()));
}

pub(crate) fn record_coupled_row(e: &Episode, data: &mut Vec<f64>) {
    let s = &e.system;
    let c = e.last_command;
    record_row(&s.miner, s.elapsed_s(), [c[0], c[1]], e.yaw_unwrapped_rad, &e.last_tally, data);
    let joints = s.chain.joint_forces();
    let before = data.len();
    record_pipeline_row(&s.chain, &s.layout, &s.ship, &joints, s.time_s, c, data);
    // The pipeline row starts with its own time, which the miner's row already has (exact, as t_s).
    data.remove(before);
    let f = s.hose_force_body_n();
    data.extend_from_slice(&[s.hose_top_tension_n(), f.x, f.y, f.z]);
    let r = &e.reading;
    data.extend_from_slice(&[
        e.at.s_m,
        e.at.cross_track_m,
        e.heading_error_rad().to_degrees(),
        r.hose_max_tension_n,
        r.hose_stretch_fraction,
        r.buffer_clearance_m,
        r.lift_deflection_deg / e.monitor.config.lift_deflection_max_deg,
        e.violations.len() as f64,
    ]);
}
