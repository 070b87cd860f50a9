//! Domain randomisation: the ranges of `configs/env/mining.toml [randomize]` and the uniform draw from an
//! environment's own stream (an episode's draws are [`super::episode`]'s).

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::check::check_range;
use crate::config::{SeaSpectrum, SystemConfig, SEA_HS_M, SEA_TP_S};
use crate::error::Problem;

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RandomizeRanges {
    pub sediment_phi_deg: [f64; 2],
    pub sediment_cohesion_pa: [f64; 2],
    pub sediment_k_phi_factor: [f64; 2],
    /// At the surface.
    pub current_speed_m_s: [f64; 2],
    pub heave_amplitude_m: [f64; 2],
    pub initial_cross_track_m: [f64; 2],
    pub initial_heading_deg: [f64; 2],
    /// At the seafloor; the velocity is linear in depth between the two.
    pub current_bottom_speed_m_s: [f64; 2],
    /// The surface current's direction from the miner's initial heading, degrees.
    pub current_direction_deg: [f64; 2],
    /// How far the direction turns from the surface to the seafloor, degrees.
    pub current_turn_with_depth_deg: [f64; 2],
    /// An irregular sea's significant height and peak period (`ship.sea`, which must then be irregular);
    /// absent, the system's. With an irregular sea each episode also draws its realisation's seed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sea_hs_m: Option<[f64; 2]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sea_tp_s: Option<[f64; 2]>,
}

/// The ranges an env config's `[randomize]` may leave out (the system's value then stands), beside those
/// it lists: the names a `randomize` argument may give.
pub const OPTIONAL_RANDOMIZE_KEYS: [&str; 2] = ["sea_hs_m", "sea_tp_s"];

/// The widest current and start the env's randomisation may draw and a sweep (io::sweep) may set:
/// [min, max]. The static start is verified (deepsea bench static) for turns with depth up to 90 degrees.
pub const CURRENT_SPEED_M_S: [f64; 2] = [0.0, 2.0];
pub const CURRENT_DIRECTION_DEG: [f64; 2] = [-360.0, 360.0];
pub const CURRENT_TURN_WITH_DEPTH_DEG: [f64; 2] = [-90.0, 90.0];
pub const INITIAL_CROSS_TRACK_M: [f64; 2] = [-20.0, 20.0];
pub const INITIAL_HEADING_DEG: [f64; 2] = [-90.0, 90.0];

impl RandomizeRanges {
    pub(super) fn check(&self, problems: &mut Vec<Problem>) {
        let r = self;
        check_range(problems, "randomize.sediment_phi_deg", r.sediment_phi_deg, 0.0, 44.0);
        check_range(problems, "randomize.sediment_cohesion_pa", r.sediment_cohesion_pa, 0.0, 1e6);
        check_range(problems, "randomize.sediment_k_phi_factor", r.sediment_k_phi_factor, 0.0, 100.0);
        let [speed_lo, speed_hi] = CURRENT_SPEED_M_S;
        check_range(problems, "randomize.current_speed_m_s", r.current_speed_m_s, speed_lo, speed_hi);
        check_range(problems, "randomize.heave_amplitude_m", r.heave_amplitude_m, 0.0, 10.0);
        check_range(
            problems,
            "randomize.initial_cross_track_m",
            r.initial_cross_track_m,
            INITIAL_CROSS_TRACK_M[0],
            INITIAL_CROSS_TRACK_M[1],
        );
        check_range(
            problems,
            "randomize.initial_heading_deg",
            r.initial_heading_deg,
            INITIAL_HEADING_DEG[0],
            INITIAL_HEADING_DEG[1],
        );
        check_range(problems, "randomize.current_bottom_speed_m_s", r.current_bottom_speed_m_s, speed_lo, speed_hi);
        check_range(
            problems,
            "randomize.current_direction_deg",
            r.current_direction_deg,
            CURRENT_DIRECTION_DEG[0],
            CURRENT_DIRECTION_DEG[1],
        );
        check_range(
            problems,
            "randomize.current_turn_with_depth_deg",
            r.current_turn_with_depth_deg,
            CURRENT_TURN_WITH_DEPTH_DEG[0],
            CURRENT_TURN_WITH_DEPTH_DEG[1],
        );
        if let Some(hs) = r.sea_hs_m {
            check_range(problems, "randomize.sea_hs_m", hs, SEA_HS_M[0], SEA_HS_M[1]);
        }
        if let Some(tp) = r.sea_tp_s {
            check_range(problems, "randomize.sea_tp_s", tp, SEA_TP_S[0], SEA_TP_S[1]);
        }
    }
}

/// A system value a range draws: the range's key, the system's key, and how a draw sets it.
type Drawn = (&'static str, [f64; 2], &'static str, fn(&mut SystemConfig, f64));

impl RandomizeRanges {
    /// The ranges whose ends, drawn into `system`, break one of its own checks (`SystemConfig::validate`:
    /// its physical ranges and the relations between values), one problem per range naming the end and
    /// the system's rule: so that no episode is drawn outside what a system file may hold.
    pub fn problems_with(&self, system: &SystemConfig) -> Vec<Problem> {
        let drawn: [Drawn; 4] = [
            ("randomize.sediment_phi_deg", self.sediment_phi_deg, "sediment.phi_deg", |c, v| c.sediment.phi_deg = v),
            ("randomize.sediment_cohesion_pa", self.sediment_cohesion_pa, "sediment.cohesion_pa", |c, v| {
                c.sediment.cohesion_pa = v
            }),
            ("randomize.sediment_k_phi_factor", self.sediment_k_phi_factor, "sediment.k_phi", |c, v| {
                c.sediment.k_phi *= v
            }),
            ("randomize.heave_amplitude_m", self.heave_amplitude_m, "ship.heave_amplitude_m", |c, v| {
                c.ship.heave_amplitude_m = v
            }),
        ];
        let mut problems = Vec::new();
        let mut drawn = drawn.to_vec();
        let set_hs: fn(&mut SystemConfig, f64) = |c, v| c.ship.sea.hs_m = v;
        let set_tp: fn(&mut SystemConfig, f64) = |c, v| c.ship.sea.tp_s = v;
        let sea = [
            ("randomize.sea_hs_m", self.sea_hs_m, "ship.sea.hs_m", set_hs),
            ("randomize.sea_tp_s", self.sea_tp_s, "ship.sea.tp_s", set_tp),
        ];
        // The regular sea's heave amplitude sets nothing in an irregular sea: a range drawing it there would
        // randomise nothing, so it is refused (a pinned value draws nothing).
        let heave = self.heave_amplitude_m;
        if system.ship.sea.spectrum != SeaSpectrum::Regular && heave[1] > heave[0] {
            problems.push(Problem {
                key: "randomize.heave_amplitude_m".into(),
                value: format!("[{}, {}]", heave[0], heave[1]),
                allowed: "draws the regular sea's heave amplitude, which sets nothing in the system's irregular \
                          sea (ship.sea.spectrum); pin it to one value ([a, a]) and draw randomize.sea_hs_m instead"
                    .into(),
            });
        }
        for (key, range, system_key, apply) in sea {
            let Some(range) = range else { continue };
            if system.ship.sea.spectrum == SeaSpectrum::Regular {
                problems.push(Problem {
                    key: key.into(),
                    value: format!("[{}, {}]", range[0], range[1]),
                    allowed: "draws an irregular sea's value, but the system's ship.sea.spectrum is \"regular\"; \
                              set it to \"jonswap\" or \"pierson_moskowitz\", or drop this range"
                        .into(),
                });
            } else {
                drawn.push((key, range, system_key, apply));
            }
        }
        for (key, range, system_key, apply) in drawn {
            let broken = range.iter().find_map(|&end| {
                let mut c = system.clone();
                apply(&mut c, end);
                // The system itself passed these checks when it was loaded: any problem is the end's.
                c.validate().into_iter().next().map(|p| (end, p))
            });
            if let Some((end, p)) = broken {
                problems.push(Problem {
                    key: key.into(),
                    value: format!("[{}, {}]", range[0], range[1]),
                    allowed: format!(
                        "its end {end} sets {system_key} so that the system's {} = {}: {}",
                        p.key, p.value, p.allowed
                    ),
                });
            }
        }
        problems
    }
}

/// A uniform draw from `r`, or `r[0]` without touching the stream when the range is a single value (so a
/// pinned range leaves the stream as it was).
pub(crate) fn draw(rng: &mut ChaCha8Rng, r: [f64; 2]) -> f64 {
    if r[1] > r[0] {
        rng.random_range(r[0]..r[1])
    } else {
        r[0]
    }
}
