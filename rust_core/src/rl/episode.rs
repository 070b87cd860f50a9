//! An episode drawn from an env's spec and stream: its path (the fixed one or a generated one) and, with
//! randomisation on, its sediment, current, heave and start offsets.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::config::{EnvSpec, PathSource};
use super::randomize::draw;
use crate::config::SeaSpectrum;
use crate::error::Result;
use crate::physics::{CurrentProfile, StaticStarts};
use crate::system::Episode;

/// An episode's path: the fixed one, or one the lane generator makes from a seed drawn from `rng`, with
/// that seed. Seeds are drawn below 2^63 so that every int64 holds them: Gymnasium's vector envs put
/// info values into int64 arrays (a seed above failed SyncVectorEnv's step), and `evaluate(seed=)` takes
/// one. (Before, the whole u64 was drawn; a seed whose top bit was clear gives the same path as then.)
pub(super) fn draw_path(spec: &EnvSpec, rng: &mut ChaCha8Rng) -> (crate::system::MiningPath, Option<u64>) {
    match &spec.path {
        PathSource::Fixed(p) => (p.clone(), None),
        PathSource::Random(g) => {
            let seed = draw_seed(rng);
            (g.generate(seed, [0.0, 0.0]), Some(seed))
        }
    }
}

/// A seed for a generator of its own (a path's, a sea's), in 63 bits: see [`draw_path`].
fn draw_seed(rng: &mut ChaCha8Rng) -> u64 {
    rng.random::<u64>() & (u64::MAX >> 1)
}

/// Draws an episode's path and conditions from `rng` and builds its start; also the seed of a drawn
/// path (None for a fixed one).
pub(super) fn draw_episode(
    spec: &EnvSpec,
    rng: &mut ChaCha8Rng,
    starts: &mut StaticStarts,
) -> Result<(Episode, Option<u64>)> {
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
        // Only in an irregular sea, so the regular sea's episodes keep their stream.
        if config.ship.sea.spectrum != SeaSpectrum::Regular {
            if let Some(hs) = r.sea_hs_m {
                config.ship.sea.hs_m = draw(rng, hs);
            }
            if let Some(tp) = r.sea_tp_s {
                config.ship.sea.tp_s = draw(rng, tp);
            }
            config.ship.sea.seed = draw_seed(rng);
        }
        if speed > 0.0 || bottom > 0.0 {
            // The 50/50 `against` draw is the older along-or-against choice; a uniform direction
            // turned by 180 degrees half the time is still uniform.
            let (_, h) = path.point_at(0.0);
            let direction = (h + heading_offset).to_degrees() + from_heading_deg + if against { 180.0 } else { 0.0 };
            current = CurrentProfile::linear_in_depth(speed, bottom, direction, turn_deg, config.water.depth_m);
        }
    }
    Ok((Episode::with_offset_reusing(&config, path, current, lateral, heading_offset, starts)?, path_seed))
}
