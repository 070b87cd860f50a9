//! What an action means: the four components clipped to [-1, 1], scaled to the tracks and the ship
//! (directly, or as a correction of the baseline controller's command), held to the drives' limits.

use serde::{Deserialize, Serialize};

use crate::config::SystemConfig;
use crate::error::Problem;
use crate::math::wrap_angle_rad;
use crate::system::{relay_turn_m_s, Episode};

/// Action components: left track, right track, ship along the path, ship across it.
pub const ACT: usize = 4;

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
    /// The tracks as a pair: a[0] their mean speed × the drive's top speed, a[1] a turn demand through a
    /// relay. |a[1]| ≤ [`STEER_TURN_THRESHOLD`] runs them equal; beyond it they switch to the firm turning
    /// pair of the baseline's relay (the mean ∓ half of `controller.turn_track_difference_m_s`, left for
    /// a[1] > 0). Why: driving forward, a track difference of up to ±0.3 m/s hardly turns the miner in this
    /// sediment (0.4–3° in 60 s from mode I's start), while a clear switch to a firm difference breaks it
    /// into a turn, so the direct action's turns need a step change that Gaussian exploration around a
    /// driving mean rarely makes. The ship's components are the direct action's.
    Steer,
    /// The tracks as a speed and yaw-rate demand with an inner loop: a[0] their mean speed × the drive's
    /// top speed, a[1] a yaw rate × [`YAW_RATE_DEMAND_MAX_RAD_S`] (+ left). Every pipeline step the loop
    /// compares the demand with the miner's yaw rate: more than [`YAW_RATE_BAND_RAD_S`] short of it, the
    /// tracks take the firm turning pair of the baseline's relay towards it (the mean ∓ half of
    /// `controller.turn_track_difference_m_s`); within the band they run equal. Why: unlike `Steer`'s dead
    /// zone, every demand away from the measured rate acts, so exploring around zero turns the miner one
    /// way or the other, and the loop holds a turn of the demanded rate through the sediment's stick-slip.
    /// The ship's components correct the baseline's ship law (the buffer trailing the miner), as the
    /// residual action's do (× `residual.ship_along_m_s` / `ship_across_m_s`), so a zero ship action tows
    /// as the baseline does. Why: with the ship direct, a learnt ship that does not follow the miner round a
    /// turn lets the hose hold the miner in it (docs/benchmark.md).
    YawRate,
    /// The tracks as a speed and heading demand with the baseline's heading relay as the inner loop: a[0]
    /// their mean speed × the drive's top speed, a[1] a heading relative to the path's heading at the
    /// miner's projection × [`HEADING_DEMAND_MAX_DEG`] (+ left). Every pipeline step, with the miner's
    /// heading more than `controller.heading_deadband_deg` off the demand, the tracks take the relay's
    /// firm pair towards it; within the band they run equal. Why: the yaw-rate loop's band (0.005 rad/s)
    /// is narrower than the yaw rate's stick-slip, so a learnt policy's relay switched on the lanes too
    /// and halved its speed there (docs/benchmark.md); a heading is what a lane holds still. The ship's
    /// components are the yaw-rate mode's (a correction of the baseline's trailing law).
    Heading,
}

impl ActionMode {
    /// Every mode by the name the env's `action_mode` argument gives it.
    pub const NAMED: [(&'static str, ActionMode); 5] = [
        ("direct", ActionMode::Direct),
        ("residual", ActionMode::Residual),
        ("steer", ActionMode::Steer),
        ("yaw_rate", ActionMode::YawRate),
        ("heading", ActionMode::Heading),
    ];

    pub fn name(self) -> &'static str {
        Self::NAMED.iter().find(|(_, m)| *m == self).map_or("?", |(n, _)| n)
    }

    /// Whether the mode has an action equal to the baseline's command ([`baseline_action`]): the yaw-rate
    /// and steer modes switch their own relays, which no action makes the baseline's.
    pub fn has_baseline_action(self) -> bool {
        matches!(self, ActionMode::Direct | ActionMode::Residual | ActionMode::Heading)
    }
}

/// `"a", "b" or "c"`: names as an error's list of what is allowed.
pub fn quoted_or<'a>(names: impl Iterator<Item = &'a str>) -> String {
    let quoted: Vec<String> = names.map(|n| format!("\"{n}\"")).collect();
    match quoted.split_last() {
        Some((last, rest)) if !rest.is_empty() => format!("{} or {last}", rest.join(", ")),
        Some((last, _)) => last.clone(),
        None => String::new(),
    }
}

/// The yaw rate a demand of 1 asks for, rad/s: about what the baseline relay's firm pair turns the miner at
/// (a 3 m radius at 0.3 m/s), several times what the patterns' 15-25 m arcs need at cruise.
pub const YAW_RATE_DEMAND_MAX_RAD_S: f64 = 0.1;
/// How far the miner's yaw rate may fall short of the demand before the loop turns the tracks, rad/s.
pub const YAW_RATE_BAND_RAD_S: f64 = 0.005;

/// The heading off the path's a demand of 1 asks for, degrees: beyond the baseline's largest intercept
/// (30°), so the policy can both return to the path and lead a turn.
pub const HEADING_DEMAND_MAX_DEG: f64 = 45.0;

/// The turn demand of a steering action beyond which the tracks switch to the turning pair.
pub const STEER_TURN_THRESHOLD: f64 = 1.0 / 3.0;

/// How far a residual action of 1 moves the baseline's command, m/s.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ResidualScale {
    /// The tracks' correction is split into the pair's mean, (a_left + a_right) / 2 × this (drives the
    /// miner faster or slower) ...
    pub track_mean_m_s: f64,
    /// ... and their half difference, (a_right - a_left) / 2 × this (turns it). Equal scales make it a
    /// plain per-track correction; separate ones because in this sediment a small track difference does
    /// not turn the miner at all (docs/model.md#shear-displacement-and-shear-force), while a change of the
    /// pair's speed is safe.
    pub track_difference_m_s: f64,
    /// The ship's velocity along the path at the miner's projection.
    pub ship_along_m_s: f64,
    /// Across it (to the left): separate, because a sideways tow is what swings the hose across the miner.
    pub ship_across_m_s: f64,
}

impl ResidualScale {
    pub(super) fn check(&self, problems: &mut Vec<Problem>) {
        for (name, v) in [
            ("residual.track_mean_m_s", self.track_mean_m_s),
            ("residual.track_difference_m_s", self.track_difference_m_s),
            ("residual.ship_along_m_s", self.ship_along_m_s),
            ("residual.ship_across_m_s", self.ship_across_m_s),
        ] {
            if !(0.0..=2.0).contains(&v) {
                problems.push(Problem {
                    key: name.into(),
                    value: v.to_string(),
                    allowed: "must be in [0, 2] m/s".into(),
                });
            }
        }
    }
}

/// `a` clipped to the box [-1, 1], and how many components were outside it.
pub(super) fn clip(a: &[f32; ACT]) -> ([f64; ACT], u32) {
    let mut clipped = [0.0f64; ACT];
    let mut outside = 0;
    for k in 0..ACT {
        let v = a[k] as f64;
        clipped[k] = v.clamp(-1.0, 1.0);
        if clipped[k] != v {
            outside += 1;
        }
    }
    (clipped, outside)
}

/// The action that, in `mode`, drives now as the baseline controller would: the target an imitation of
/// the baseline learns (a training config's `[imitation]`). Direct: its command over the drives' top
/// speeds (the ship in the path frame); residual: zero; heading: its speed and its wanted heading (the
/// intercept on the path's heading a little ahead) off the path's at the projection, the ship as it tows.
/// None for the modes without one ([`ActionMode::has_baseline_action`]).
pub fn baseline_action(mode: ActionMode, e: &Episode) -> Option<[f64; ACT]> {
    if !mode.has_baseline_action() {
        return None;
    }
    let (max_track_m_s, max_ship_m_s) = e.controller.max_speeds_m_s();
    let heading = e.at.heading_rad;
    match mode {
        ActionMode::Residual => Some([0.0; ACT]),
        ActionMode::Heading => {
            if !e.is_running() {
                return Some([0.0; ACT]);
            }
            let g = e.controller.guidance(&e.system, &e.path, &e.at);
            let (_, _, yaw) = e.system.miner.state.orientation.euler_angles();
            let wanted_off_path_rad = wrap_angle_rad(yaw - g.heading_error_rad - heading);
            let demand = (wanted_off_path_rad / HEADING_DEMAND_MAX_DEG.to_radians()).clamp(-1.0, 1.0);
            Some([g.mean_speed_m_s / max_track_m_s, demand, 0.0, 0.0])
        }
        ActionMode::Direct => {
            let c = e.controller.command(&e.system, &e.path, &e.at, !e.is_running());
            let along = c[2] * heading.cos() + c[3] * heading.sin();
            let across = -c[2] * heading.sin() + c[3] * heading.cos();
            Some([c[0] / max_track_m_s, c[1] / max_track_m_s, along / max_ship_m_s, across / max_ship_m_s])
        }
        ActionMode::Steer | ActionMode::YawRate => None,
    }
}

/// A clipped action turned into speeds, held for a control step.
pub(super) struct Drive {
    mode: ActionMode,
    /// YawRate: the demanded yaw rate, rad/s; Heading: the demanded heading off the path's, rad, and the
    /// relay's dead band, rad; both: half the turning pair's difference, m/s.
    yaw_rate_demand_rad_s: f64,
    heading_demand_rad: f64,
    heading_band_rad: f64,
    turn_half_difference_m_s: f64,
    /// The tracks' part of the command (residual: a correction to add), m/s.
    tracks_m_s: [f64; 2],
    /// The ship's action along and across the path, m/s (residual: a correction to add).
    ship_path_m_s: [f64; 2],
    max_track_m_s: f64,
    max_ship_m_s: f64,
}

/// Which drive limits a control step's commands ran into.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Limited {
    pub ship_speed: bool,
    pub tracks: bool,
}

impl Drive {
    pub fn new(mode: ActionMode, residual: &ResidualScale, system: &SystemConfig, a: &[f64; ACT]) -> Self {
        let max_track_m_s = system.miner.drive.max_speed_m_s;
        let max_ship_m_s = system.ship.max_speed_m_s;
        let (tracks_m_s, ship_scale) = match mode {
            ActionMode::Direct => ([a[0] * max_track_m_s, a[1] * max_track_m_s], [max_ship_m_s, max_ship_m_s]),
            ActionMode::Steer => {
                let mean = a[0] * max_track_m_s;
                let half = if a[1].abs() > STEER_TURN_THRESHOLD {
                    0.5 * system.controller.turn_track_difference_m_s * a[1].signum()
                } else {
                    0.0
                };
                ([mean - half, mean + half], [max_ship_m_s, max_ship_m_s])
            }
            ActionMode::YawRate | ActionMode::Heading => {
                ([a[0] * max_track_m_s; 2], [residual.ship_along_m_s, residual.ship_across_m_s])
            }
            ActionMode::Residual => {
                let mean = 0.5 * (a[0] + a[1]) * residual.track_mean_m_s;
                let half_difference = 0.5 * (a[1] - a[0]) * residual.track_difference_m_s;
                ([mean - half_difference, mean + half_difference], [residual.ship_along_m_s, residual.ship_across_m_s])
            }
        };
        Drive {
            mode,
            yaw_rate_demand_rad_s: a[1] * YAW_RATE_DEMAND_MAX_RAD_S,
            heading_demand_rad: a[1] * HEADING_DEMAND_MAX_DEG.to_radians(),
            heading_band_rad: system.controller.heading_deadband_deg.to_radians(),
            turn_half_difference_m_s: 0.5 * system.controller.turn_track_difference_m_s,
            tracks_m_s,
            ship_path_m_s: [a[2] * ship_scale[0], a[3] * ship_scale[1]],
            max_track_m_s,
            max_ship_m_s,
        }
    }

    /// This pipeline step's command (left, right track, ship vx, vy) for episode `e`, held to the drives.
    pub fn command(&self, e: &mut Episode, limited: &mut Limited) -> [f64; 4] {
        let heading = e.at.heading_rad;
        let [along, across] = self.ship_path_m_s;
        let mut ship = [along * heading.cos() - across * heading.sin(), along * heading.sin() + across * heading.cos()];
        let mut tracks = self.tracks_m_s;
        // The inner loops: the baseline's relay on the yaw rate's excess over its demand, or the heading's.
        let off = match self.mode {
            ActionMode::YawRate => {
                let m = &e.system.miner.state;
                let yaw_rate_rad_s = (m.orientation.to_rotation_matrix() * m.angular_velocity_rad_s).z;
                Some((yaw_rate_rad_s - self.yaw_rate_demand_rad_s, YAW_RATE_BAND_RAD_S))
            }
            ActionMode::Heading => {
                let (_, _, yaw) = e.system.miner.state.orientation.euler_angles();
                Some((wrap_angle_rad(yaw - heading - self.heading_demand_rad), self.heading_band_rad))
            }
            _ => None,
        };
        if let Some((error, band)) = off {
            let half = relay_turn_m_s(error, band, self.turn_half_difference_m_s);
            tracks = [tracks[0] - half, tracks[1] + half];
        }
        if matches!(self.mode, ActionMode::Steer | ActionMode::YawRate | ActionMode::Heading) {
            for t in &mut tracks {
                let wanted = *t;
                *t = wanted.clamp(-self.max_track_m_s, self.max_track_m_s);
                limited.tracks |= *t != wanted;
            }
        }
        if matches!(self.mode, ActionMode::YawRate | ActionMode::Heading) {
            let base = e.baseline_command();
            ship = [base[2] + ship[0], base[3] + ship[1]];
        }
        if self.mode == ActionMode::Residual {
            let base = e.baseline_command();
            for k in 0..2 {
                let wanted = base[k] + tracks[k];
                tracks[k] = wanted.clamp(-self.max_track_m_s, self.max_track_m_s);
                limited.tracks |= tracks[k] != wanted;
            }
            ship = [base[2] + ship[0], base[3] + ship[1]];
        }
        let max_ship = self.max_ship_m_s;
        let speed = ship[0].hypot(ship[1]);
        if speed > max_ship {
            ship = [ship[0] * max_ship / speed, ship[1] * max_ship / speed];
            limited.ship_speed = true;
        }
        [tracks[0], tracks[1], ship[0], ship[1]]
    }
}
