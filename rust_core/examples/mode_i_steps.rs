//! The workload of `deepsea bench system` without the clock: the paper system on mode I under the
//! baseline, warmed up 150 s, then `SECONDS` (default 600) more, one thread. Prints a checksum of the
//! final state's bits (a change meant to give the same numbers must leave it unchanged) and the pipe's
//! counters. For instruction counts, which other load on the machine leaves alone (wall times do not):
//!   valgrind --tool=callgrind --collect-atstart=no --toggle-collect='*measured_steps_outer*' \
//!     target/release/examples/mode_i_steps 100
//! Build: `cargo build --release -p deepsea_core --example mode_i_steps`. A second argument sets
//! `solver.miner_integrator` ("backward_euler", the default, or "tr_bdf2"), a third `solver.miner_max_dt_s`.

use deepsea_core::physics::CurrentProfile;
use deepsea_core::run::bench::SYSTEM_WARM_UP_S;
use deepsea_core::system::Episode;
use deepsea_core::test_support::{configs_dir, paper_config};

#[inline(never)]
fn measured_steps(episode: &mut Episode, steps: u64) -> u64 {
    let mut taken = 0;
    while taken < steps && episode.is_running() {
        let c = episode.baseline_command();
        episode.step(c).expect("the bench run does not fail");
        taken += 1;
    }
    taken
}

fn main() {
    let seconds: f64 = std::env::args().nth(1).map_or(600.0, |s| s.parse().expect("SECONDS is a number"));
    let mut config = paper_config();
    if let Some(name) = std::env::args().nth(2) {
        config.solver.miner_integrator = deepsea_core::test_support::miner_integrator(&name);
    }
    if let Some(max_dt_s) = std::env::args().nth(3) {
        config.solver.miner_max_dt_s = Some(max_dt_s.parse().expect("MAX_DT_S is a number"));
    }
    let path = deepsea_core::io::env::resolve_path("I", 0, Some(&configs_dir())).expect("mode I resolves");
    let mut episode = Episode::new(&config, path, CurrentProfile::still()).expect("the start converges");
    let dt = episode.system.dt_s();
    measured_steps(&mut episode, (SYSTEM_WARM_UP_S / dt).round() as u64);
    let steps = measured_steps_outer(&mut episode, (seconds / dt).ceil() as u64);
    let s = &episode.system;
    let mut hash: u64 = 0xcbf29ce484222325;
    let mut mix = |x: f64| {
        hash ^= x.to_bits();
        hash = hash.wrapping_mul(0x100000001b3);
    };
    for p in &s.chain.state.position_m {
        p.iter().for_each(|&c| mix(c));
    }
    for v in &s.chain.state.velocity_m_s {
        v.iter().for_each(|&c| mix(c));
    }
    s.miner.state.position_m.iter().for_each(|&c| mix(c));
    s.miner.state.velocity_m_s.iter().for_each(|&c| mix(c));
    println!(
        "{steps} steps to t = {:.1} s; state checksum {hash:016x}; pipe Jacobian remakes {}",
        episode.time_s(),
        s.chain.jacobian_refreshes
    );
}

/// The timed window, named apart from the warm-up so callgrind can collect it alone.
#[inline(never)]
fn measured_steps_outer(episode: &mut Episode, steps: u64) -> u64 {
    measured_steps(episode, steps)
}
