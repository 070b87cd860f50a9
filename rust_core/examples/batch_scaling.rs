//! How a batch of copies of the warmed-up mode I run (the workload of `deepsea bench system`'s batch rows)
//! scales from one thread to two, and what one call costs:
//!   batch_scaling [N [SECONDS [THREADS [CALL_S]]]]     (defaults 8, 60, 2, 1)
//! steps N copies for SECONDS each, CALL_S simulated seconds per call (as the bench and the RL env step),
//! and prints the wall time without the warm-up, and the simulated seconds per wall second.
//! Two processes of N/2 copies on one thread each give the machine's own scaling for the same work, which
//! no thread pool can beat; time them together and take the slower one's wall time:
//!   (batch_scaling 32 60 1 & batch_scaling 32 60 1; wait)   against   batch_scaling 64 60 1
//! Build: `cargo build --release -p deepsea_core --example batch_scaling`.
use deepsea_core::run::bench::{time_batch_of_copies, warmed_up_run};
use deepsea_core::test_support::{configs_dir, paper_config};

fn main() {
    let mut args = std::env::args().skip(1);
    let mut next = |name: &str, default: f64| -> f64 {
        args.next().map_or(default, |s| s.parse().unwrap_or_else(|_| panic!("{name} is a number, not {s:?}")))
    };
    let n = next("N", 8.0) as usize;
    let seconds = next("SECONDS", 60.0);
    let threads = next("THREADS", 2.0) as usize;
    let call_s = next("CALL_S", 1.0);
    let path = deepsea_core::io::env::resolve_path("I", 0, Some(&configs_dir())).expect("mode I resolves");
    let warm = warmed_up_run(&paper_config(), &path).expect("the warm-up does not fail");
    let dt = warm.system.dt_s();
    let per_call = (call_s / dt).round() as usize;
    let steps = ((seconds / dt).round() as usize).max(1);
    let (wall_s, simulated_s) = time_batch_of_copies(&warm, n, threads, steps, per_call).expect("no run fails");
    println!("n {n} threads {threads}: {wall_s:.3} s wall, {:.0} sim-s/wall-s", simulated_s / wall_s);
}
