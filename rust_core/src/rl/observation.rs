//! The observation: [`OBSERVATION`], one table of named entries (unit and the scale that brings each to
//! order one; docs/environment.md#observation is generated from this one), and [`observe`], which measures every entry
//! in the path frame at the miner's projection. The first [`OBS_BASE`] entries are every id's; the last
//! [`TURN_ENTRIES`] are appended where `[task] turn_observation` is on.

use super::config::EnvSpec;
use crate::system::Episode;

impl EnvSpec {
    /// The observation's entries: the base ones, and the turn entries where `[task]` asks for them.
    pub fn observation_len(&self) -> usize {
        if self.env.task.turn_observation {
            OBS
        } else {
            OBS_BASE
        }
    }
}

/// How an entry's measured value becomes its observation.
#[derive(Debug, Clone, Copy)]
pub enum Scale {
    /// (value − offset) / by.
    By { offset: f64, by: f64 },
    /// value × factor: where the documented scale is a reciprocal without an exact binary value (1/20 m),
    /// so the product the trained policies saw stays the same bits.
    Times(f64),
    /// (value − offset) / by with (offset, by) taken from the configs, where the scale repeats a value
    /// they keep.
    FromConfig(fn(&EnvSpec) -> (f64, f64)),
}

/// One observation entry.
#[derive(Debug, Clone, Copy)]
pub struct ObservationEntry {
    pub name: &'static str,
    /// The unit of the measured value (before the scale).
    pub unit: &'static str,
    pub scale: Scale,
}

/// Entries of the base observation (every id's), and of the longest one (with the turn entries that
/// `[task] turn_observation` appends).
pub const OBS_BASE: usize = 30;
pub const OBS: usize = OBS_BASE + TURN_ENTRIES;
/// The turn entries: what a learner needs to anticipate a turn that the base entries give only at the
/// projection or as a fraction of a path whose length varies 2-4 times between patterns.
pub const TURN_ENTRIES: usize = 6;
/// Every observation entry lies in ±this (entries are scaled to order one; the bound only catches states
/// far outside the model's domain, whose episodes a limit ends anyway).
pub const OBSERVATION_BOUND: f64 = 100.0;
/// The path points the observation previews, m ahead of the miner's projection.
const PREVIEW_M: [f64; 3] = [5.0, 15.0, 30.0];

const fn by(by: f64) -> Scale {
    Scale::By { offset: 0.0, by }
}

const fn entry(name: &'static str, unit: &'static str, scale: Scale) -> ObservationEntry {
    ObservationEntry { name, unit, scale }
}

/// The observation, in order.
pub const OBSERVATION: [ObservationEntry; OBS] = [
    // The miner's distance left of the path.
    entry("cross_track", "m", by(5.0)),
    // sin and cos of (miner heading - path heading).
    entry("heading_error_sin", "-", by(1.0)),
    entry("heading_error_cos", "-", by(1.0)),
    // Body-frame forward and leftward speed; yaw rate counter-clockwise positive.
    entry("miner_forward_speed", "m/s", by(0.5)),
    entry("miner_lateral_speed", "m/s", by(0.5)),
    entry("miner_yaw_rate", "rad/s", by(0.05)),
    entry("slip_left", "-", by(1.0)),
    entry("slip_right", "-", by(1.0)),
    // Sprocket track speeds after the drive's lag.
    entry("track_speed_left", "m/s", by(1.0)),
    entry("track_speed_right", "m/s", by(1.0)),
    // The path point PREVIEW_M ahead, in the miner's body frame, over its distance.
    entry("preview_5m_ahead", "m", by(PREVIEW_M[0])),
    entry("preview_5m_left", "m", by(PREVIEW_M[0])),
    entry("preview_15m_ahead", "m", by(PREVIEW_M[1])),
    entry("preview_15m_left", "m", by(PREVIEW_M[1])),
    entry("preview_30m_ahead", "m", by(PREVIEW_M[2])),
    entry("preview_30m_left", "m", by(PREVIEW_M[2])),
    // Curvature at the projection (+ left).
    entry("path_curvature", "1/m", Scale::Times(20.0)),
    // Miner minus buffer, and minus the ship's hang-off, horizontal, in the path frame.
    entry("miner_from_buffer_along", "m", by(50.0)),
    entry("miner_from_buffer_across", "m", by(50.0)),
    entry("miner_from_ship_along", "m", by(50.0)),
    entry("miner_from_ship_across", "m", by(50.0)),
    entry("ship_velocity_along", "m/s", by(1.0)),
    entry("ship_velocity_across", "m/s", by(1.0)),
    // The lift pipe's chord from vertical, over its limit.
    entry("lift_deflection", "deg", Scale::FromConfig(|s| (0.0, s.system.limits.lift_deflection_max_deg))),
    // Its change over the last control step.
    entry("lift_deflection_rate", "deg/s", by(0.05)),
    // The hose force on the miner in its body frame. The lateral scale is the paper's 5 kN, not the reward's
    // band (the training configs narrow that band, and the policies' inputs must not move with it).
    entry("hose_force_long", "N", by(10_000.0)),
    entry("hose_force_lat", "N", by(5_000.0)),
    // Vertical: its place in the band that costs nothing (12.5-22.5 kN: the centre 17.5 kN, over the
    // half-width 5 kN).
    entry(
        "hose_force_vert",
        "N",
        Scale::FromConfig(|s| {
            let [lo, hi] = s.env.hose_band.vert_n;
            ((lo + hi) / 2.0, (hi - lo) / 2.0)
        }),
    ),
    // The tension below the buffer.
    entry("hose_top_tension", "N", by(50_000.0)),
    // Arc length reached over the path's length.
    entry("progress", "-", by(1.0)),
    // The turn entries ([task] turn_observation). Arc length from the projection to where the next turn
    // starts (0 inside a turn; with no turn left, to the path's end).
    entry("next_turn_distance", "m", by(50.0)),
    // That turn's signed sweep, + left (0 with none left): ±1 for the patterns' 90° corners.
    entry("next_turn_angle", "rad", by(std::f64::consts::FRAC_PI_2)),
    // The path's curvature PREVIEW_M ahead of the projection (+ left).
    entry("curvature_5m_ahead", "1/m", Scale::Times(20.0)),
    entry("curvature_15m_ahead", "1/m", Scale::Times(20.0)),
    entry("curvature_30m_ahead", "1/m", Scale::Times(20.0)),
    // Arc length left to the path's end.
    entry("path_remaining", "m", by(100.0)),
];

/// The entries' names, in order.
pub const OBSERVATION_NAMES: [&str; OBS] = {
    let mut names = [""; OBS];
    let mut i = 0;
    while i < OBS {
        names[i] = OBSERVATION[i].name;
        i += 1;
    }
    names
};

/// The table's scales with the configs' values filled in (once per env spec).
#[derive(Debug, Clone)]
pub(super) struct Scales([Resolved; OBS]);

#[derive(Debug, Clone, Copy)]
enum Resolved {
    By { offset: f64, by: f64 },
    Times(f64),
}

impl Scales {
    pub fn new(spec: &EnvSpec) -> Self {
        Scales(OBSERVATION.map(|e| match e.scale {
            Scale::By { offset, by } => Resolved::By { offset, by },
            Scale::Times(factor) => Resolved::Times(factor),
            Scale::FromConfig(f) => {
                let (offset, by) = f(spec);
                Resolved::By { offset, by }
            }
        }))
    }
}

/// The observation of episode `e` (all [`OBS`] entries; an env without the turn entries hands out the
/// first [`OBS_BASE`]); `previous_deflection_deg` (the deflection one control step ago) is moved on to now.
/// Entries that a blown-up state leaves non-finite are written as 0.
pub(super) fn observe(spec: &EnvSpec, scales: &Scales, e: &Episode, previous_deflection_deg: &mut f64) -> [f32; OBS] {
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
        preview[2 * k] = cy * dx + sy * dy;
        preview[2 * k + 1] = -sy * dx + cy * dy;
    }
    let buffer = s.chain.state.position_m[s.layout.buffer_index];
    let (bx, by) = to_path(m.position_m.x - buffer.x, m.position_m.y - buffer.y);
    let (hang, _) = s.ship.hang_off(s.time_s);
    let (sx, sy2) = to_path(m.position_m.x - hang.x, m.position_m.y - hang.y);
    let (vx, vy) = to_path(s.ship.velocity_m_s[0], s.ship.velocity_m_s[1]);
    let deflection = e.reading.lift_deflection_deg;
    let deflection_rate = (deflection - *previous_deflection_deg) / spec.env.control_dt_s;
    *previous_deflection_deg = deflection;
    let f = s.hose_force_body_n();
    // The turn entries only where the env hands them out (an older id's observation stops before them).
    let mut turn = [0.0; TURN_ENTRIES];
    if spec.observation_len() == OBS {
        let remaining_m = e.path.length_m - e.at.s_m;
        let (next_turn_m, next_turn_rad) = match e.path.next_turn(e.at.s_m) {
            Some((start_m, sweep_rad)) => ((start_m - e.at.s_m).max(0.0), sweep_rad),
            None => (remaining_m, 0.0),
        };
        let ahead = |d: f64| e.path.curvature_at(e.at.s_m + d);
        turn = [next_turn_m, next_turn_rad, ahead(PREVIEW_M[0]), ahead(PREVIEW_M[1]), ahead(PREVIEW_M[2]), remaining_m];
    }
    // In the order of OBSERVATION.
    let values: [f64; OBS] = [
        e.at.cross_track_m,
        he.sin(),
        he.cos(),
        body_velocity.x,
        body_velocity.y,
        yaw_rate,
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
        e.path.curvature_at(e.at.s_m),
        bx,
        by,
        sx,
        sy2,
        vx,
        vy,
        deflection,
        deflection_rate,
        f.x,
        f.y,
        f.z,
        s.hose_top_tension_n(),
        e.at.s_m / e.path.length_m,
        turn[0],
        turn[1],
        turn[2],
        turn[3],
        turn[4],
        turn[5],
    ];
    let mut out = [0.0f32; OBS];
    for ((o, v), scale) in out.iter_mut().zip(values).zip(&scales.0) {
        let v = match *scale {
            Resolved::By { offset, by } => (v - offset) / by,
            Resolved::Times(factor) => v * factor,
        };
        *o = if v.is_finite() { v.clamp(-OBSERVATION_BOUND, OBSERVATION_BOUND) as f32 } else { 0.0 };
    }
    out
}
