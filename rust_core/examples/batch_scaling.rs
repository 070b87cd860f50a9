//! How a batch of copies of the warmed-up mode I run (the workload of `deepsea bench system`'s batch rows)
//! scales from one thread to two, and what one call costs:
//!   batch_scaling N SECONDS THREADS [CALL_S]
//! steps N copies for SECONDS each, CALL_S simulated seconds per call (default 1, as the bench and the RL
//! env step), and prints the wall time without the warm-up. Two processes of N/2 copies on one thread each
//! give the machine's own scaling for the same work, which no thread pool can beat.
//! Build: `cargo build --release -p deepsea_core --example batch_scaling`.
use deepsea_core::physics::CurrentProfile;
use deepsea_core::run::bench::SYSTEM_WARM_UP_S;
use deepsea_core::system::{Batch, Episode};
use deepsea_core::test_support::{configs_dir, paper_config};

fn main() {
    let mut args = std::env::args().skip(1);
    let n: usize = args.next().map_or(8, |s| s.parse().unwrap());
    let seconds: f64 = args.next().map_or(60.0, |s| s.parse().unwrap());
    let threads: usize = args.next().map_or(2, |s| s.parse().unwrap());
    let call_s: f64 = args.next().map_or(1.0, |s| s.parse().unwrap());
    let config = paper_config();
    let path = deepsea_core::io::env::resolve_path("I", 0, Some(&configs_dir())).unwrap();
    let mut warm = Episode::new(&config, path, CurrentProfile::still()).unwrap();
    let dt = warm.system.dt_s();
    for _ in 0..(SYSTEM_WARM_UP_S / dt).round() as u64 {
        let c = warm.baseline_command();
        warm.step(c).unwrap();
    }
    let mut batch = Batch::new(vec![warm.clone(); n], threads).unwrap();
    let per_call = (call_s / dt).round() as usize;
    let calls = (seconds / call_s).round() as usize;
    let start = std::time::Instant::now();
    for _ in 0..calls {
        batch.advance(None, per_call).unwrap();
    }
    let wall = start.elapsed().as_secs_f64();
    println!("n {n} threads {threads}: {:.3} s wall, {:.0} sim-s/wall-s", wall, n as f64 * seconds / wall);
}
