//! Study (not a test): the coupled system on mode I's start under random track commands held 1 s (an
//! untrained direct-action policy's), with the adaptive miner steps' counts and their mean length.
//!   cargo run --release -p deepsea_core --example coupled_random_study -- 120
use deepsea_core::physics::CurrentProfile;
use deepsea_core::system::Episode;
use deepsea_core::test_support::{configs_dir, paper_config, Uniform};

fn main() {
    let seconds: usize = std::env::args().nth(1).map_or(120, |s| s.parse().unwrap());
    let config = paper_config();
    let path = deepsea_core::io::env::resolve_path("I", 0, Some(&configs_dir())).unwrap();
    let mut e = Episode::new(&config, path, CurrentProfile::still()).unwrap();
    let mut uniform = Uniform(0x9e3779b97f4a7c15);
    let t = std::time::Instant::now();
    let mut unconverged = 0;
    for _ in 0..seconds {
        let cmd = [0.6 * uniform.sample(), 0.6 * uniform.sample()];
        for _ in 0..10 {
            let tally = e.system.step(cmd, [0.0, 0.0]).unwrap();
            unconverged += tally.unconverged;
        }
    }
    let m = &e.system.miner;
    println!(
        "{seconds} s: wall {:.2} s; adaptive steps accepted {} rejected {} (mean accepted {:.4} s); unconverged {unconverged}; miner at ({:.2}, {:.2})",
        t.elapsed().as_secs_f64(),
        m.adaptive_steps_accepted,
        m.adaptive_steps_rejected,
        seconds as f64 / m.adaptive_steps_accepted.max(1) as f64,
        m.state.position_m.x,
        m.state.position_m.y
    );
}
