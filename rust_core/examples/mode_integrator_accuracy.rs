//! Study (not a test): mode I and mode II under the baseline, the coupled system's first SECONDS (default
//! 600) with the default steps and with TR-BDF2's (`solver.miner_integrator = "tr_bdf2"`, longest step 0.05
//! and 0.1 s) against the converged reference of the sensitivity test (fixed 0.001 s miner steps, 0.01 s
//! pipeline steps). Worst differences sampled each second: the miner's position and yaw, the tracks' slip
//! (where the belt runs at 0.05 m/s or more) and thrust, and the hose's force on the miner.
//!   cargo run --release -p deepsea_core --example mode_integrator_accuracy -- 600
use deepsea_core::config::{MinerIntegrator, SystemConfig};
use deepsea_core::physics::{CurrentProfile, LEFT, RIGHT};
use deepsea_core::system::Episode;
use deepsea_core::test_support::{configs_dir, paper_config};

/// x, y, yaw (deg), slip left, right, thrust left, right (N), belt left, right (m/s), hose force x, y, z (N).
type Sample = [f64; 12];

fn run(config: &SystemConfig, mode: &str, seconds: f64) -> (Vec<Sample>, f64) {
    let path = deepsea_core::io::env::resolve_path(mode, 0, Some(&configs_dir())).expect("the mode resolves");
    let mut e = Episode::new(config, path, CurrentProfile::still()).expect("the start converges");
    let per_second = (1.0 / e.system.dt_s()).round() as u64;
    let clock = std::time::Instant::now();
    let mut out = Vec::new();
    let mut steps = 0u64;
    while e.is_running() && (out.len() as f64) < seconds {
        let c = e.baseline_command();
        e.step(c).expect("the run does not fail");
        steps += 1;
        if steps.is_multiple_of(per_second) {
            let m = &e.system.miner;
            let s = m.state;
            let t = m.loads().tracks;
            let h = e.system.hose_force_world_n();
            out.push([
                s.position_m.x,
                s.position_m.y,
                s.orientation.euler_angles().2.to_degrees(),
                t[LEFT].slip,
                t[RIGHT].slip,
                t[LEFT].thrust_n,
                t[RIGHT].thrust_n,
                s.track_speed_m_s[LEFT],
                s.track_speed_m_s[RIGHT],
                h.x,
                h.y,
                h.z,
            ]);
        }
    }
    (out, clock.elapsed().as_secs_f64())
}

fn main() {
    let seconds: f64 = std::env::args().nth(1).map_or(600.0, |s| s.parse().expect("SECONDS is a number"));
    let mut reference = paper_config();
    reference.solver.dt_s = 0.001;
    reference.solver.miner_cruise_dt_s = 0.001;
    reference.solver.miner_step_tolerance_m_s = 0.0;
    reference.solver.pipe_dt_s = 0.01;
    let default = paper_config();
    let tr = |max_dt_s: f64| {
        let mut c = paper_config();
        c.solver.miner_integrator = MinerIntegrator::TrBdf2;
        c.solver.miner_max_dt_s = Some(max_dt_s);
        c
    };
    println!("mode stepping        pos_m    yaw_deg  slip     thrust_N  hose_N   (samples, wall s)");
    for mode in ["I", "II"] {
        let (r, _) = run(&reference, mode, seconds);
        for (name, config) in [("default", default.clone()), ("tr_bdf2 0.05", tr(0.05)), ("tr_bdf2 0.1", tr(0.1))] {
            let (a, wall_s) = run(&config, mode, seconds);
            let mut w = [0.0f64; 5];
            for (a, r) in a.iter().zip(&r) {
                w[0] = w[0].max((a[0] - r[0]).hypot(a[1] - r[1]));
                let turn = (a[2] - r[2]).rem_euclid(360.0);
                w[1] = w[1].max(turn.min(360.0 - turn));
                for k in 0..2 {
                    if r[7 + k].abs() >= 0.05 {
                        w[2] = w[2].max((a[3 + k] - r[3 + k]).abs());
                    }
                    w[3] = w[3].max((a[5 + k] - r[5 + k]).abs());
                }
                w[4] = w[4].max(((a[9] - r[9]).powi(2) + (a[10] - r[10]).powi(2) + (a[11] - r[11]).powi(2)).sqrt());
            }
            println!(
                "{mode:4} {name:14} {:8.4} {:8.4} {:8.5} {:9.1} {:8.1}  ({}, {wall_s:.2})",
                w[0],
                w[1],
                w[2],
                w[3],
                w[4],
                a.len().min(r.len())
            );
        }
    }
}
