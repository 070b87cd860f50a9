//! The constraint cost (Safety-Gymnasium's convention): per step a non-negative number, 0 when every
//! constraint holds, here the count of constraints the step's end state breaks. The constraints are the
//! ones this task has by nature (the lift pipe's deflection, the hose's force on the miner, the buffer's
//! height above the seafloor), their thresholds in `configs/env/mining.toml [cost]`. Constrained RL reads
//! the cost apart from the reward; `penalize_in_reward = false` then takes the reward's own penalty terms
//! for the same quantities out, so the two formulations do not mix.

use serde::{Deserialize, Serialize};

use super::check::check_range;
use crate::error::Problem;

/// Declares [`CostTerms`] and [`COST_TERMS`] from one list of names, in order.
macro_rules! cost_terms {
    ($($(#[$doc:meta])* $name:ident),* $(,)?) => {
        /// One step's constraint indicators (1 broken, 0 held), by constraint.
        #[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
        pub struct CostTerms {
            $($(#[$doc])* pub $name: f64,)*
        }

        /// The cost terms' names, in the order of [`CostTerms::to_array`].
        pub const COST_TERMS: [&str; [$(stringify!($name)),*].len()] = [$(stringify!($name)),*];

        impl CostTerms {
            pub fn to_array(&self) -> [f64; COST_TERMS.len()] {
                [$(self.$name),*]
            }

            /// The step's cost: the sum of its terms.
            pub fn total(&self) -> f64 {
                self.to_array().iter().sum()
            }
        }
    };
}

cost_terms! {
    /// The lift pipe's deflection above `lift_deflection_fraction` × `limits.lift_deflection_max_deg`.
    lift_deflection,
    /// The hose's force on the miner (its body frame) outside the cost's band on any component.
    hose_force,
    /// The buffer's lower joint lower above the seafloor than `buffer_clearance_m`.
    buffer_clearance,
}

/// `configs/env/mining.toml [cost]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CostConfig {
    /// The share of the deflection limit above which a step costs.
    pub lift_deflection_fraction: f64,
    /// The hose force on the miner (body frame: long, lat, vert) inside which a step costs nothing, N.
    pub hose_long_n: [f64; 2],
    pub hose_lat_n: [f64; 2],
    pub hose_vert_n: [f64; 2],
    /// The buffer's height above the seafloor below which a step costs, m.
    pub buffer_clearance_m: f64,
    /// false: the reward's `lift_deflection` and `hose_force` terms are weighted 0, so those quantities
    /// reach the agent through the cost alone.
    pub penalize_in_reward: bool,
}

impl CostConfig {
    pub(super) fn check(&self, problems: &mut Vec<Problem>) {
        if !(self.lift_deflection_fraction > 0.0 && self.lift_deflection_fraction <= 1.0) {
            problems.push(Problem {
                key: "cost.lift_deflection_fraction".into(),
                value: self.lift_deflection_fraction.to_string(),
                allowed: "must be in (0, 1] (a share of limits.lift_deflection_max_deg)".into(),
            });
        }
        for (name, r) in
            [("hose_long_n", self.hose_long_n), ("hose_lat_n", self.hose_lat_n), ("hose_vert_n", self.hose_vert_n)]
        {
            check_range(problems, &format!("cost.{name}"), r, -1e7, 1e7);
        }
        if !(self.buffer_clearance_m.is_finite() && self.buffer_clearance_m >= 0.0) {
            problems.push(Problem {
                key: "cost.buffer_clearance_m".into(),
                value: self.buffer_clearance_m.to_string(),
                allowed: "must be a height >= 0 m".into(),
            });
        }
    }
}

/// What a step's end state gives the cost.
pub(super) struct CostInputs {
    pub lift_deflection_deg: f64,
    pub lift_deflection_max_deg: f64,
    /// (long, lat, vert), N.
    pub hose_force_body_n: [f64; 3],
    pub buffer_clearance_m: f64,
}

pub(super) fn cost(c: &CostConfig, i: &CostInputs) -> CostTerms {
    let indicator = |broken: bool| if broken { 1.0 } else { 0.0 };
    let outside = |v: f64, b: [f64; 2]| !(v >= b[0] && v <= b[1]);
    let f = i.hose_force_body_n;
    CostTerms {
        // Written so that a NaN reading (a blown-up state) counts as broken.
        lift_deflection: indicator(!(i.lift_deflection_deg <= c.lift_deflection_fraction * i.lift_deflection_max_deg)),
        hose_force: indicator(
            outside(f[0], c.hose_long_n) || outside(f[1], c.hose_lat_n) || outside(f[2], c.hose_vert_n),
        ),
        buffer_clearance: indicator(!(i.buffer_clearance_m >= c.buffer_clearance_m)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn config() -> CostConfig {
        CostConfig {
            lift_deflection_fraction: 0.75,
            hose_long_n: [-10e3, 5e3],
            hose_lat_n: [-5e3, 5e3],
            hose_vert_n: [12.5e3, 22.5e3],
            buffer_clearance_m: 40.0,
            penalize_in_reward: true,
        }
    }

    fn inside() -> CostInputs {
        CostInputs {
            lift_deflection_deg: 5.9,
            lift_deflection_max_deg: 8.0,
            hose_force_body_n: [-9e3, 4e3, 17e3],
            buffer_clearance_m: 190.0,
        }
    }

    #[test]
    fn zero_when_every_constraint_holds_and_one_per_constraint_broken() {
        let c = config();
        assert_eq!(cost(&c, &inside()).total(), 0.0);
        let deflected = CostInputs { lift_deflection_deg: 6.1, ..inside() };
        assert_eq!(cost(&c, &deflected), CostTerms { lift_deflection: 1.0, ..CostTerms::default() });
        for f in [[-11e3, 0.0, 17e3], [0.0, -5.5e3, 17e3], [0.0, 0.0, 23e3]] {
            let pulled = CostInputs { hose_force_body_n: f, ..inside() };
            assert_eq!(cost(&c, &pulled), CostTerms { hose_force: 1.0, ..CostTerms::default() }, "{f:?}");
        }
        let low = CostInputs { buffer_clearance_m: 39.0, ..deflected };
        assert_eq!(cost(&c, &low).total(), 2.0);
        let blown = CostInputs {
            lift_deflection_deg: f64::NAN,
            hose_force_body_n: [f64::NAN; 3],
            buffer_clearance_m: f64::NAN,
            ..inside()
        };
        assert_eq!(cost(&c, &blown).total(), 3.0);
    }

    #[test]
    fn out_of_range_thresholds_are_named() {
        let mut bad = config();
        bad.lift_deflection_fraction = 1.5;
        bad.hose_lat_n = [1.0, -1.0];
        bad.buffer_clearance_m = -1.0;
        let mut problems = Vec::new();
        bad.check(&mut problems);
        let keys: Vec<&str> = problems.iter().map(|p| p.key.as_str()).collect();
        assert_eq!(keys, ["cost.lift_deflection_fraction", "cost.hose_lat_n", "cost.buffer_clearance_m"]);
    }
}
