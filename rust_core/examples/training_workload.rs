//! What PPO from scratch asks of the env on the default task (DeepSeaPathFollowingYawRate-v0, as
//! configs/env/variants.toml declares it): 16 envs on one thread, a new random lane pattern each episode,
//! autoreset, and actions drawn as an untrained policy of `log_std_init = -0.5` draws them (a Gaussian of
//! σ = e^−0.5 around zero, clipped to the box). Resets (the static start) are part of the workload, as in
//! training. Prints the steps taken, the episodes ended and a checksum of every observation's and reward's
//! bits. For instruction counts:
//!   valgrind --tool=callgrind --collect-atstart=no --toggle-collect='*measured_training_steps*' \
//!     target/release/examples/training_workload 40
//! Build: `cargo build --release -p deepsea_core --example training_workload`. The argument is the control
//! steps of all 16 envs (default 100).

use deepsea_core::io::env::{load_variants, EnvArgs, LooseTable};
use deepsea_core::rl::{VecEnvCore, ACT};
use deepsea_core::test_support::configs_dir;

const VARIANT: &str = "DeepSeaPathFollowingYawRate-v0";
const NUM_ENVS: usize = 16;

/// A fixed xorshift stream, so the actions are the same on every machine and build.
fn next_uniform(state: &mut u64) -> f64 {
    *state ^= *state << 13;
    *state ^= *state >> 7;
    *state ^= *state << 17;
    ((*state >> 11) as f64 + 0.5) / (1u64 << 53) as f64
}

/// A standard normal by Box–Muller from the same stream.
fn next_normal(state: &mut u64) -> f64 {
    let (u, v) = (next_uniform(state), next_uniform(state));
    (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
}

#[inline(never)]
fn measured_training_steps(core: &mut VecEnvCore, steps: usize, hash: &mut u64) -> usize {
    let sigma = (-0.5f64).exp();
    let mut stream = 0x9e3779b97f4a7c15u64;
    let mut mix = |x: f64| {
        *hash ^= x.to_bits();
        *hash = hash.wrapping_mul(0x100000001b3);
    };
    let mut ended = 0;
    for _ in 0..steps {
        let actions: Vec<f32> =
            (0..NUM_ENVS * ACT).map(|_| (sigma * next_normal(&mut stream)).clamp(-1.0, 1.0) as f32).collect();
        let results = core.step(&actions).expect("the workload does not fail");
        let entries = core.observation_len();
        for (i, r) in results.iter().enumerate() {
            mix(r.reward);
            core.observations[i][..entries].iter().for_each(|&o| mix(o as f64));
            ended += usize::from(r.terminated || r.truncated);
        }
    }
    ended
}

fn table(value: &toml::Value) -> LooseTable {
    match serde_json::to_value(value).expect("a TOML table is JSON") {
        serde_json::Value::Object(map) => map,
        other => panic!("a variant's table argument is a table, not {other}"),
    }
}

fn main() {
    let steps: usize = std::env::args().nth(1).map_or(100, |s| s.parse().expect("STEPS is a count"));
    let dir = configs_dir();
    let variants = load_variants(&dir.join("env").join("variants.toml")).expect("variants.toml loads");
    let (_, variant) = variants.iter().find(|(id, _)| id == VARIANT).expect("the default task is declared");
    let mut args =
        EnvArgs { num_envs: NUM_ENVS as i64, threads: 1, config_dir: Some(dir), seed: Some(0), ..Default::default() };
    for (key, value) in &variant.kwargs {
        match key.as_str() {
            "path" => args.path = value.as_str().expect("path is a string").into(),
            "action_mode" => args.action_mode = value.as_str().expect("action_mode is a string").into(),
            "randomize" => args.randomize = value.as_bool().expect("randomize is a bool"),
            "termination" => args.termination = Some(table(value)),
            "task" => args.task = Some(table(value)),
            "reward" => args.reward = Some(table(value)),
            "hose_band" => args.hose_band = Some(table(value)),
            other => panic!("{VARIANT}'s argument {other} is not mapped by this example"),
        }
    }
    let mut core = args.build().expect("the default task's envs start");
    let mut hash: u64 = 0xcbf29ce484222325;
    let ended = measured_training_steps(&mut core, steps, &mut hash);
    println!("{steps} control steps of {NUM_ENVS} envs, {ended} episodes ended; checksum {hash:016x}");
}
