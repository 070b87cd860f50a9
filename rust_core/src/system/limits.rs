//! Operating limits of the coupled system (`[limits]`), read after every pipeline step.

use crate::config::LimitsConfig;
use crate::physics::CoupledSystem;

/// The quantities the limits bound, at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LimitReading {
    /// Angle of the lift pipe's chord (ship joint to buffer joint) from vertical, degrees.
    pub lift_deflection_deg: f64,
    /// Largest tension in the hose: its connectors and both ends, N.
    pub hose_max_tension_n: f64,
    /// Buffer's lower joint to the miner's attachment, over the hose's length.
    pub hose_stretch_fraction: f64,
    /// The smaller |slip| of the two tracks.
    pub slip_min: f64,
    /// Height of the buffer's lower joint above the seafloor, m.
    pub buffer_clearance_m: f64,
    /// Distance of the miner from its path, m (filled in by the episode, which knows the path).
    pub cross_track_m: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Violation {
    /// One of [`LIMIT_NAMES`], or of the RL env's own endings (`crate::rl::STALL`, `crate::rl::OFF_PATH`).
    pub limit: &'static str,
    pub time_s: f64,
    pub value: f64,
    /// What the config allows, in words, e.g. "limits.lift_deflection_max_deg = 8".
    pub allowed: String,
}

pub const LIMIT_NAMES: [&str; 6] =
    ["lift_deflection", "hose_tension", "hose_stretched", "miner_stuck", "buffer_clearance", "off_path"];

#[derive(Debug, Clone, PartialEq)]
pub struct LimitMonitor {
    pub config: LimitsConfig,
    stuck_for_s: f64,
}

pub fn read_limits(system: &CoupledSystem) -> LimitReading {
    let chain = &system.chain;
    let layout = &system.layout;
    let hose_top = chain.bottom_point(layout.buffer_index);
    let (attachment, _) = system.attachment_world();
    let hose_length: f64 = chain.bodies[layout.buffer_index + 1..].iter().map(|b| b.length_m).sum();
    let tracks = &system.miner.loads().tracks;
    LimitReading {
        lift_deflection_deg: chain.lift_deflection_deg(layout),
        hose_max_tension_n: system.hose_max_tension_n(),
        hose_stretch_fraction: (attachment - hose_top).norm() / hose_length,
        slip_min: tracks[0].slip.abs().min(tracks[1].slip.abs()),
        buffer_clearance_m: hose_top.z - system.floor.height_m,
        cross_track_m: 0.0,
    }
}

impl LimitMonitor {
    pub fn new(config: &LimitsConfig) -> Self {
        LimitMonitor { config: config.clone(), stuck_for_s: 0.0 }
    }

    /// Checks one step's reading; `driving` says whether the miner was asked to move.
    pub fn check(&mut self, r: &LimitReading, driving: bool, time_s: f64, dt_s: f64) -> Vec<Violation> {
        let c = &self.config;
        let mut out = Vec::new();
        let mut v =
            |limit: &'static str, value: f64, allowed: String| out.push(Violation { limit, time_s, value, allowed });
        if !(r.lift_deflection_deg <= c.lift_deflection_max_deg) {
            v(
                "lift_deflection",
                r.lift_deflection_deg,
                format!("limits.lift_deflection_max_deg = {}", c.lift_deflection_max_deg),
            );
        }
        if !(r.hose_max_tension_n <= c.hose_tension_rating_n) {
            v(
                "hose_tension",
                r.hose_max_tension_n,
                format!("limits.hose_tension_rating_n = {}", c.hose_tension_rating_n),
            );
        }
        if !(r.hose_stretch_fraction < c.hose_stretch_max_fraction) {
            v(
                "hose_stretched",
                r.hose_stretch_fraction,
                format!("limits.hose_stretch_max_fraction = {}", c.hose_stretch_max_fraction),
            );
        }
        self.stuck_for_s = if driving && r.slip_min > c.stuck_slip { self.stuck_for_s + dt_s } else { 0.0 };
        // The tolerance keeps a sum of equal steps from missing the limit by round-off.
        if self.stuck_for_s >= c.stuck_time_s - 1e-9 * c.stuck_time_s {
            v(
                "miner_stuck",
                self.stuck_for_s,
                format!("slip above limits.stuck_slip = {} for limits.stuck_time_s = {}", c.stuck_slip, c.stuck_time_s),
            );
        }
        if !(r.buffer_clearance_m >= c.buffer_clearance_min_m) {
            v(
                "buffer_clearance",
                r.buffer_clearance_m,
                format!("limits.buffer_clearance_min_m = {}", c.buffer_clearance_min_m),
            );
        }
        if !(r.cross_track_m.abs() <= c.cross_track_max_m) {
            v("off_path", r.cross_track_m, format!("within ±limits.cross_track_max_m = {}", c.cross_track_max_m));
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn monitor() -> LimitMonitor {
        LimitMonitor::new(&crate::test_support::paper_config().limits)
    }

    fn fine() -> LimitReading {
        LimitReading {
            lift_deflection_deg: 2.0,
            hose_max_tension_n: 5e4,
            hose_stretch_fraction: 0.5,
            slip_min: 0.05,
            buffer_clearance_m: 190.0,
            cross_track_m: 1.0,
        }
    }

    #[test]
    fn each_limit_trips_alone_and_nan_trips_too() {
        let mut m = monitor();
        assert!(m.check(&fine(), true, 0.0, 0.1).is_empty());
        type Spoil = fn(&mut LimitReading);
        let cases: [(&str, Spoil); 6] = [
            ("lift_deflection", |r| r.lift_deflection_deg = 8.5),
            ("hose_tension", |r| r.hose_max_tension_n = 3.1e5),
            ("hose_stretched", |r| r.hose_stretch_fraction = 0.96),
            ("buffer_clearance", |r| r.buffer_clearance_m = 5.0),
            ("off_path", |r| r.cross_track_m = -31.0),
            ("lift_deflection", |r| r.lift_deflection_deg = f64::NAN),
        ];
        for (name, f) in cases {
            let mut r = fine();
            f(&mut r);
            let v = m.check(&r, true, 1.0, 0.1);
            assert_eq!(v.len(), 1, "{name}: {v:?}");
            assert_eq!(v[0].limit, name);
        }
    }

    #[test]
    fn stuck_needs_high_slip_for_the_whole_time_while_driving() {
        let mut m = monitor();
        let stuck = LimitReading { slip_min: 0.95, ..fine() };
        let dt = 0.1;
        let steps = (m.config.stuck_time_s / dt).round() as usize;
        for _ in 0..steps - 1 {
            assert!(m.check(&stuck, true, 0.0, dt).is_empty());
        }
        // Standing still does not count, and resets the clock.
        assert!(m.check(&stuck, false, 0.0, dt).is_empty());
        for _ in 0..steps - 1 {
            assert!(m.check(&stuck, true, 0.0, dt).is_empty());
        }
        let v = m.check(&stuck, true, 0.0, dt);
        assert_eq!(v.len(), 1);
        assert_eq!(v[0].limit, "miner_stuck");
    }
}
