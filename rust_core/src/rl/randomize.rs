//! Domain randomisation: the ranges of `configs/env/mining.toml [randomize]` and the per-episode draws
//! from an environment's own stream.

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::config::{check_range, EnvSpec, PathSource};
use crate::error::{Problem, Result};
use crate::physics::CurrentProfile;
use crate::system::Episode;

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
}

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
        check_range(problems, "randomize.initial_cross_track_m", r.initial_cross_track_m, INITIAL_CROSS_TRACK_M[0], INITIAL_CROSS_TRACK_M[1]);
        check_range(problems, "randomize.initial_heading_deg", r.initial_heading_deg, INITIAL_HEADING_DEG[0], INITIAL_HEADING_DEG[1]);
        check_range(problems, "randomize.current_bottom_speed_m_s", r.current_bottom_speed_m_s, speed_lo, speed_hi);
        check_range(problems, "randomize.current_direction_deg", r.current_direction_deg, CURRENT_DIRECTION_DEG[0], CURRENT_DIRECTION_DEG[1]);
        check_range(problems, "randomize.current_turn_with_depth_deg", r.current_turn_with_depth_deg, CURRENT_TURN_WITH_DEPTH_DEG[0], CURRENT_TURN_WITH_DEPTH_DEG[1]);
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

/// An episode's path: the fixed one, or one the lane generator makes from a seed drawn from `rng`, with
/// that seed. Seeds are drawn below 2^63 so that every int64 holds them: Gymnasium's vector envs put
/// info values into int64 arrays (a seed above failed SyncVectorEnv's step), and `evaluate(seed=)` takes
/// one. (Before, the whole u64 was drawn; a seed whose top bit was clear gives the same path as then.)
pub(super) fn draw_path(spec: &EnvSpec, rng: &mut ChaCha8Rng) -> (crate::system::MiningPath, Option<u64>) {
    match &spec.path {
        PathSource::Fixed(p) => (p.clone(), None),
        PathSource::Random(g) => {
            let seed = rng.random::<u64>() & (u64::MAX >> 1);
            (g.generate(seed, [0.0, 0.0]), Some(seed))
        }
    }
}

/// Draws an episode's path and conditions from `rng` and builds its start; also the seed of a drawn
/// path (None for a fixed one).
pub(super) fn draw_episode(spec: &EnvSpec, rng: &mut ChaCha8Rng) -> Result<(Episode, Option<u64>)> {
    let (path, path_seed) = draw_path(spec, rng);
    let mut config = spec.system.clone();
    let (mut lateral, mut heading_offset, mut current) = (0.0, 0.0, CurrentProfile::still());
    if spec.randomize {
        let r = &spec.env.randomize;
        config.sediment.phi_deg = draw(rng, r.sediment_phi_deg);
        config.sediment.cohesion_pa = draw(rng, r.sediment_cohesion_pa);
        config.sediment.k_phi *= draw(rng, r.sediment_k_phi_factor);
        let speed = draw(rng, r.current_speed_m_s);
        let against = rng.random_bool(0.5);
        config.ship.heave_amplitude_m = draw(rng, r.heave_amplitude_m);
        lateral = draw(rng, r.initial_cross_track_m);
        heading_offset = draw(rng, r.initial_heading_deg).to_radians();
        // Drawn after the older draws, and (`draw`) only from ranges that are not a single value, so
        // a config that pins them keeps its random stream from before they existed.
        let bottom = draw(rng, r.current_bottom_speed_m_s);
        let from_heading_deg = draw(rng, r.current_direction_deg);
        let turn_deg = draw(rng, r.current_turn_with_depth_deg);
        if speed > 0.0 || bottom > 0.0 {
            // The 50/50 `against` draw is the older along-or-against choice; a uniform direction
            // turned by 180 degrees half the time is still uniform.
            let (_, h) = path.point_at(0.0);
            let direction = (h + heading_offset).to_degrees() + from_heading_deg + if against { 180.0 } else { 0.0 };
            current = CurrentProfile::linear_in_depth(speed, bottom, direction, turn_deg, config.water.depth_m);
        }
    }
    Ok((Episode::with_offset(&config, path, current, lateral, heading_offset)?, path_seed))
}
