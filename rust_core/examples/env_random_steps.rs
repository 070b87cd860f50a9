//! The RL workload that `mode_i_steps` leaves out: one env on mode I under random direct actions, a new
//! uniform action in [-1, 1]⁴ every control step (what an untrained policy sends), so the tracks are never
//! commanded alike and the miner takes its turning step throughout. Prints a checksum of every
//! observation's and reward's bits. For instruction counts:
//!   valgrind --tool=callgrind --collect-atstart=no --toggle-collect='*measured_env_steps*' \
//!     target/release/examples/env_random_steps 60
//! Build: `cargo build --release -p deepsea_core --example env_random_steps`. A second argument sets
//! `solver.miner_integrator` ("backward_euler", the default, or "tr_bdf2"), a third `solver.miner_max_dt_s`.

use deepsea_core::io::env::{load_env_config, resolve_path};
use deepsea_core::rl::{ActionMode, Autoreset, EnvSpec, PathSource, VecEnvCore, ACT};
use deepsea_core::test_support::{configs_dir, paper_config};

/// A fixed xorshift stream, so the actions are the same on every machine and build.
fn next_action(state: &mut u64) -> f32 {
    *state ^= *state << 13;
    *state ^= *state >> 7;
    *state ^= *state << 17;
    ((*state >> 40) as f32 / (1u64 << 24) as f32) * 2.0 - 1.0
}

#[inline(never)]
fn measured_env_steps(core: &mut VecEnvCore, steps: usize, hash: &mut u64) -> usize {
    let mut stream = 0x9e3779b97f4a7c15u64;
    let mut mix = |x: f64| {
        *hash ^= x.to_bits();
        *hash = hash.wrapping_mul(0x100000001b3);
    };
    for k in 0..steps {
        let action: Vec<f32> = (0..ACT).map(|_| next_action(&mut stream)).collect();
        let r = core.step(&action).expect("the workload does not fail");
        mix(r[0].reward);
        let entries = core.observation_len();
        core.observations[0][..entries].iter().for_each(|&o| mix(o as f64));
        if r[0].terminated || r[0].truncated {
            return k + 1;
        }
    }
    steps
}

fn main() {
    let steps: usize = std::env::args().nth(1).map_or(120, |s| s.parse().expect("STEPS is a count"));
    let mut system = paper_config();
    if let Some(name) = std::env::args().nth(2) {
        system.solver.miner_integrator = deepsea_core::test_support::miner_integrator(&name);
    }
    if let Some(max_dt_s) = std::env::args().nth(3) {
        system.solver.miner_max_dt_s = Some(max_dt_s.parse().expect("MAX_DT_S is a number"));
    }
    let env =
        load_env_config(&configs_dir().join("env").join("mining.toml"), &[], None, None).expect("mining.toml loads");
    let spec = EnvSpec {
        system,
        path: PathSource::Fixed(resolve_path("mode_I", 0, Some(&configs_dir())).expect("mode I resolves")),
        env,
        randomize: false,
        action_mode: ActionMode::Direct,
    };
    let mut core = VecEnvCore::new(spec, 1, 1, Autoreset::Disabled, Some(0)).expect("the env starts");
    core.reset_all(None).expect("the env resets");
    let mut hash: u64 = 0xcbf29ce484222325;
    let taken = measured_env_steps(&mut core, steps, &mut hash);
    println!("{taken} control steps of random direct actions; checksum {hash:016x}");
}
