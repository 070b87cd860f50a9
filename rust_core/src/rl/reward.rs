//! The reward: a sum of named terms, each its raw value times its weight (the pattern of Gymnasium's
//! MuJoCo v5 envs: one struct of terms, the weights by the same names). The terms' names, the weights'
//! keys in `configs/env/mining.toml [reward]` and `info["reward_terms"]` all come from [`RewardTerms`].

use serde::{Deserialize, Serialize};

use super::check::check_range;
use crate::error::Problem;

/// Declares [`RewardTerms`] and [`REWARD_TERMS`] from one list of names, in order.
macro_rules! reward_terms {
    ($($(#[$doc:meta])* $name:ident),* $(,)?) => {
        /// One number per reward term: the weights (`[reward]`), or one step's weighted terms.
        #[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
        #[serde(deny_unknown_fields)]
        pub struct RewardTerms {
            $($(#[$doc])* pub $name: f64,)*
        }

        /// The reward terms' names, in the order of [`RewardTerms::to_array`].
        pub const REWARD_TERMS: [&str; [$(stringify!($name)),*].len()] = [$(stringify!($name)),*];

        impl RewardTerms {
            pub fn to_array(&self) -> [f64; REWARD_TERMS.len()] {
                [$(self.$name),*]
            }

            pub fn from_array(a: [f64; REWARD_TERMS.len()]) -> Self {
                let [$($name),*] = a;
                RewardTerms { $($name),* }
            }
        }
    };
}

reward_terms! {
    /// Arc length gained this step over (cruise speed × control_dt): about 1 at cruise.
    progress,
    /// −(cross-track error / [`CROSS_TRACK_SCALE_M`])², at most [`TERM_CAP`].
    cross_track,
    /// −(heading error / [`HEADING_SCALE_RAD`])², at most [`TERM_CAP`].
    heading,
    /// −x² / max(1 − x, [`DEFLECTION_MARGIN_FLOOR`]), x = deflection / `limits.lift_deflection_max_deg`.
    lift_deflection,
    /// −Σ over long, lat, vert of (distance outside [`HoseBand`] / [`HOSE_EXCESS_SCALE_N`])².
    hose_force,
    /// −|a − a_previous|² / 4 (actions in [-1, 1]).
    action_rate,
    /// −1 on the step a limit ends the episode (or the simulation fails).
    limit,
    /// +1 on the step the path is completed.
    completion,
}

/// The weights, by term name (`configs/env/mining.toml [reward]`).
pub type RewardWeights = RewardTerms;

/// The cross-track error that costs one (before the weight), m.
pub const CROSS_TRACK_SCALE_M: f64 = 2.0;
/// The heading error that costs one, rad.
pub const HEADING_SCALE_RAD: f64 = 0.2;
/// The largest size of the cross-track and heading terms, so a state far off the path does not swamp
/// the others.
pub const TERM_CAP: f64 = 10.0;
/// The deflection term's denominator stays above this: steep towards the limit, finite beyond it.
pub const DEFLECTION_MARGIN_FLOOR: f64 = 0.05;
/// The hose force outside its band that costs one, N.
pub const HOSE_EXCESS_SCALE_N: f64 = 5000.0;

impl RewardWeights {
    pub(super) fn check(&self, problems: &mut Vec<Problem>) {
        for (name, v) in REWARD_TERMS.iter().zip(self.to_array()) {
            if !v.is_finite() {
                problems.push(Problem {
                    key: format!("reward.{name}"),
                    value: v.to_string(),
                    allowed: "must be a finite weight".into(),
                });
            }
        }
    }
}

/// The hose force on the miner (its body frame, N) that costs nothing.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HoseBand {
    pub long_n: [f64; 2],
    pub lat_n: [f64; 2],
    pub vert_n: [f64; 2],
}

impl HoseBand {
    pub(super) fn check(&self, problems: &mut Vec<Problem>) {
        for (name, r) in [("long_n", self.long_n), ("lat_n", self.lat_n), ("vert_n", self.vert_n)] {
            check_range(problems, &format!("hose_band.{name}"), r, -1e7, 1e7);
        }
    }
}

/// What one step's state gives the reward, before the weights.
pub(super) struct RewardInputs {
    /// Arc length gained this step, m, and what cruise speed gains in a control step, m.
    pub progress_m: f64,
    pub cruise_step_m: f64,
    pub cross_track_m: f64,
    pub heading_error_rad: f64,
    pub lift_deflection_deg: f64,
    pub lift_deflection_max_deg: f64,
    /// The hose force on the miner in its body frame (long, lat, vert), N.
    pub hose_force_body_n: [f64; 3],
    /// Σ over the action's components of (a − a_previous)².
    pub action_change_sq: f64,
    pub limit_broken: bool,
    pub completed: bool,
}

/// The terms that `[task] penalty_cap` holds together, by index in [`REWARD_TERMS`]: every term but
/// progress, limit and completion.
const PENALTY_TERMS: [usize; 5] = [1, 2, 3, 4, 5];

/// The names of the terms that `[task] penalty_cap` holds together.
pub const PENALTY_TERM_NAMES: [&str; PENALTY_TERMS.len()] = {
    let mut names = [""; PENALTY_TERMS.len()];
    let mut i = 0;
    while i < names.len() {
        names[i] = REWARD_TERMS[PENALTY_TERMS[i]];
        i += 1;
    }
    names
};

/// The step's weighted terms and their sum. Where `penalty_cap` > 0 and the penalty terms take more than
/// it together, they are scaled down by one factor to take exactly it. A state that blew up gives no
/// usable reward: then the reward is −|limit weight|, all in the `limit` term (the failure says why).
pub(super) fn reward(w: &RewardWeights, band: &HoseBand, penalty_cap: f64, i: &RewardInputs) -> (f64, RewardTerms) {
    let x = i.lift_deflection_deg / i.lift_deflection_max_deg;
    let outside = |v: f64, b: [f64; 2]| {
        if v < b[0] {
            b[0] - v
        } else if v > b[1] {
            v - b[1]
        } else {
            0.0
        }
    };
    let f = i.hose_force_body_n;
    let raw = RewardTerms {
        progress: i.progress_m / i.cruise_step_m,
        cross_track: -(i.cross_track_m / CROSS_TRACK_SCALE_M).powi(2).min(TERM_CAP),
        heading: -(i.heading_error_rad / HEADING_SCALE_RAD).powi(2).min(TERM_CAP),
        lift_deflection: -(x * x) / (1.0 - x).max(DEFLECTION_MARGIN_FLOOR),
        hose_force: -[(f[0], band.long_n), (f[1], band.lat_n), (f[2], band.vert_n)]
            .iter()
            .map(|(v, b)| (outside(*v, *b) / HOSE_EXCESS_SCALE_N).powi(2))
            .sum::<f64>(),
        action_rate: -i.action_change_sq / 4.0,
        limit: if i.limit_broken { -1.0 } else { 0.0 },
        completion: if i.completed { 1.0 } else { 0.0 },
    };
    let (raw, weights) = (raw.to_array(), w.to_array());
    let mut terms = [0.0; REWARD_TERMS.len()];
    for k in 0..terms.len() {
        terms[k] = weights[k] * raw[k];
    }
    if penalty_cap > 0.0 {
        let taken = -PENALTY_TERMS.iter().map(|&k| terms[k]).sum::<f64>();
        if taken > penalty_cap {
            let factor = penalty_cap / taken;
            for k in PENALTY_TERMS {
                terms[k] *= factor;
            }
        }
    }
    let total: f64 = terms.iter().sum();
    if !total.is_finite() {
        let limit = -w.limit.abs();
        return (limit, RewardTerms { limit, ..RewardTerms::default() });
    }
    (total, RewardTerms::from_array(terms))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inputs() -> RewardInputs {
        RewardInputs {
            progress_m: 0.5,
            cruise_step_m: 0.5,
            cross_track_m: 4.0,
            heading_error_rad: 0.3,
            lift_deflection_deg: 6.0,
            lift_deflection_max_deg: 8.0,
            hose_force_body_n: [-16_000.0, 0.0, 17_500.0],
            action_change_sq: 1.0,
            limit_broken: false,
            completed: true,
        }
    }

    fn band() -> HoseBand {
        HoseBand { long_n: [-10_000.0, 5_000.0], lat_n: [-5_000.0, 5_000.0], vert_n: [12_500.0, 22_500.0] }
    }

    #[test]
    fn the_cap_holds_the_penalties_together_and_leaves_the_rest() {
        assert_eq!(PENALTY_TERM_NAMES, ["cross_track", "heading", "lift_deflection", "hose_force", "action_rate"]);
        let w = RewardWeights {
            progress: 1.0,
            cross_track: 0.5,
            heading: 0.1,
            lift_deflection: 1.0,
            hose_force: 0.2,
            action_rate: 0.05,
            limit: 50.0,
            completion: 50.0,
        };
        let (free_total, free) = reward(&w, &band(), 0.0, &inputs());
        let (total, capped) = reward(&w, &band(), 0.5, &inputs());
        let (f, c) = (free.to_array(), capped.to_array());
        let taken: f64 = PENALTY_TERMS.iter().map(|&k| -f[k]).sum();
        // By hand: 0.5 (4/2)^2 + 0.1 (0.3/0.2)^2 + 0.75^2/0.25 + 0.2 (6/5)^2 + 0.05/4.
        let by_hand = 2.0 + 0.225 + 2.25 + 0.288 + 0.0125;
        assert!((taken - by_hand).abs() < 1e-12, "{taken} vs {by_hand}");
        let capped_taken: f64 = PENALTY_TERMS.iter().map(|&k| -c[k]).sum();
        assert!((capped_taken - 0.5).abs() < 1e-12);
        for k in PENALTY_TERMS {
            assert!((c[k] / f[k] - 0.5 / taken).abs() < 1e-12, "{} keeps its share", REWARD_TERMS[k]);
        }
        for k in [0, 6, 7] {
            assert_eq!(c[k], f[k], "{}", REWARD_TERMS[k]);
        }
        assert!((total - c.iter().sum::<f64>()).abs() < 1e-12 && total > free_total);
        // Under the cap nothing changes, bit for bit.
        assert_eq!(reward(&w, &band(), 10.0, &inputs()), (free_total, free));
    }
}
