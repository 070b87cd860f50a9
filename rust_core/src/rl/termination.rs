//! The episode's own endings, beside the system's `[limits]`: design choices of the RL task
//! (`configs/env/mining.toml [termination]`), not of the physics. An episode that stalls (its arc length
//! along the path grows less than `stall_progress_m` over `stall_time_s`) or leaves the path by more than
//! `cross_track_max_m` ends as a broken limit does: terminated, the reward's `limit` term, status
//! `limit_broken`, and a violation named [`STALL`] or [`OFF_PATH`] in `info["limit_violations"]`.
//! Every value 0 (the default) is off, so an env config without the section steps as before.

use std::collections::VecDeque;

use serde::{Deserialize, Serialize};

use crate::error::Problem;
use crate::system::Violation;

/// The violation's name when the episode stalled.
pub const STALL: &str = "stalled";
/// The violation's name when the miner left the env's (tighter) band around the path.
pub const OFF_PATH: &str = "off_path_env";

/// The largest stall window, s (a day: beyond any path's run).
const STALL_TIME_MAX_S: f64 = 86_400.0;

/// `configs/env/mining.toml [termination]`; 0 turns a check off.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TerminationConfig {
    /// The arc length the miner must gain over any `stall_time_s`, m.
    pub stall_progress_m: f64,
    /// The stall check's window, s.
    pub stall_time_s: f64,
    /// The distance from the path that ends the episode, m (0: the system's `limits.cross_track_max_m`
    /// alone; a value must not exceed it, [`TerminationConfig::check_against_system`]).
    pub cross_track_max_m: f64,
}

impl TerminationConfig {
    pub(super) fn check(&self, problems: &mut Vec<Problem>) {
        let (p, t) = (self.stall_progress_m, self.stall_time_s);
        if !(p.is_finite() && p >= 0.0) {
            problems.push(Problem {
                key: "termination.stall_progress_m".into(),
                value: p.to_string(),
                allowed: "must be 0 (off) or a distance > 0 m".into(),
            });
        }
        if !(t.is_finite() && (0.0..=STALL_TIME_MAX_S).contains(&t)) {
            problems.push(Problem {
                key: "termination.stall_time_s".into(),
                value: t.to_string(),
                allowed: format!("must be 0 (off) or in (0, {STALL_TIME_MAX_S}] s"),
            });
        } else if p.is_finite() && p >= 0.0 && (p > 0.0) != (t > 0.0) {
            problems.push(Problem {
                key: "termination.stall_time_s".into(),
                value: t.to_string(),
                allowed: format!("must be 0 together with termination.stall_progress_m (= {p}), or > 0 together with it: both 0 turn the stall check off"),
            });
        }
        let c = self.cross_track_max_m;
        if !(c.is_finite() && c >= 0.0) {
            problems.push(Problem {
                key: "termination.cross_track_max_m".into(),
                value: c.to_string(),
                allowed: "must be 0 (the system's limits.cross_track_max_m) or a distance > 0 m".into(),
            });
        }
    }

    /// The off-path distance must be tighter than the system's limit, which alone ends an episode beyond it.
    pub fn check_against_system(&self, system_cross_track_max_m: f64) -> Option<Problem> {
        (self.cross_track_max_m > system_cross_track_max_m).then(|| Problem {
            key: "termination.cross_track_max_m".into(),
            value: self.cross_track_max_m.to_string(),
            allowed: format!("must be 0 (the system's limits.cross_track_max_m = {system_cross_track_max_m}) or in (0, {system_cross_track_max_m}] m"),
        })
    }

    fn stall_on(&self) -> bool {
        self.stall_time_s > 0.0
    }
}

/// An episode's arc length over the stall window: (time, arc length) at the end of its control steps,
/// the oldest at or before the window's start.
#[derive(Debug, Clone, Default)]
pub(super) struct StallWindow {
    samples: VecDeque<(f64, f64)>,
}

impl StallWindow {
    pub fn reset(&mut self, time_s: f64, s_m: f64) {
        self.samples.clear();
        self.samples.push_back((time_s, s_m));
    }

    /// Records the step's end and returns the episode's ending, if the step brings one.
    pub fn check(&mut self, c: &TerminationConfig, time_s: f64, s_m: f64, cross_track_m: f64) -> Option<Violation> {
        if c.cross_track_max_m > 0.0 && !(cross_track_m.abs() <= c.cross_track_max_m) {
            return Some(Violation {
                limit: OFF_PATH,
                time_s,
                value: cross_track_m,
                allowed: format!("within ±termination.cross_track_max_m = {}", c.cross_track_max_m),
            });
        }
        if !c.stall_on() {
            return None;
        }
        self.samples.push_back((time_s, s_m));
        // The tolerance keeps a sum of equal steps from missing the window's start by round-off.
        let start = time_s - c.stall_time_s + 1e-9 * c.stall_time_s.max(1.0);
        while self.samples.len() > 1 && self.samples[1].0 <= start {
            self.samples.pop_front();
        }
        let (t0, s0) = self.samples[0];
        let gained = s_m - s0;
        (t0 <= start && !(gained >= c.stall_progress_m)).then(|| Violation {
            limit: STALL,
            time_s,
            value: gained,
            allowed: format!(
                "termination.stall_progress_m = {} of arc length gained over termination.stall_time_s = {}",
                c.stall_progress_m, c.stall_time_s
            ),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn config() -> TerminationConfig {
        TerminationConfig { stall_progress_m: 5.0, stall_time_s: 60.0, cross_track_max_m: 10.0 }
    }

    #[test]
    fn stall_fires_once_the_window_is_full_and_the_gain_too_small() {
        let c = config();
        let mut w = StallWindow::default();
        w.reset(0.0, 0.0);
        // Standing still: nothing until 60 s have passed, then the ending.
        for k in 1..60 {
            assert!(w.check(&c, k as f64, 0.0, 0.0).is_none(), "{k}");
        }
        let v = w.check(&c, 60.0, 0.0, 0.0).expect("stalled at 60 s");
        assert_eq!((v.limit, v.value), (STALL, 0.0));
        // 0.1 m/s gains 6 m a minute: never stalls.
        w.reset(0.0, 0.0);
        for k in 1..600 {
            assert!(w.check(&c, k as f64, 0.1 * k as f64, 0.0).is_none(), "{k}");
        }
        // Going, then stopping: fires when the last minute's gain falls under 5 m.
        w.reset(0.0, 0.0);
        let s = |k: usize| if k <= 100 { 0.5 * k as f64 } else { 50.0 };
        let first = (1..400).find(|&k| w.check(&c, k as f64, s(k), 0.0).is_some());
        // At 150 s the last minute gained 50 - 45 = 5 m (enough); at 151 s 4.5 m.
        assert_eq!(first, Some(151));
    }

    #[test]
    fn off_path_fires_beyond_the_band_and_zero_turns_both_off() {
        let mut w = StallWindow::default();
        w.reset(0.0, 0.0);
        assert!(w.check(&config(), 1.0, 0.5, -9.99).is_none());
        let v = w.check(&config(), 2.0, 1.0, -10.01).expect("off the path");
        assert_eq!(v.limit, OFF_PATH);
        let off = TerminationConfig::default();
        w.reset(0.0, 0.0);
        for k in 1..1000 {
            assert!(w.check(&off, k as f64, 0.0, 25.0).is_none());
        }
    }

    #[test]
    fn bad_values_are_named() {
        let keys = |c: TerminationConfig| {
            let mut p = Vec::new();
            c.check(&mut p);
            p.into_iter().map(|p| p.key).collect::<Vec<_>>()
        };
        assert!(keys(config()).is_empty() && keys(TerminationConfig::default()).is_empty());
        assert_eq!(keys(TerminationConfig { stall_progress_m: -1.0, ..config() }), ["termination.stall_progress_m"]);
        assert_eq!(keys(TerminationConfig { stall_time_s: f64::NAN, ..config() }), ["termination.stall_time_s"]);
        assert_eq!(keys(TerminationConfig { stall_time_s: 0.0, ..config() }), ["termination.stall_time_s"]);
        assert_eq!(keys(TerminationConfig { cross_track_max_m: -2.0, ..config() }), ["termination.cross_track_max_m"]);
        assert!(config().check_against_system(30.0).is_none());
        assert_eq!(
            TerminationConfig { cross_track_max_m: 31.0, ..config() }
                .check_against_system(30.0)
                .map(|p| p.key)
                .as_deref(),
            Some("termination.cross_track_max_m")
        );
    }
}
