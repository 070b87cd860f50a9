//! Mode I under the baseline is ill-conditioned at its first turn: whether the outer track ends up
//! spinning (the "turn that does not turn") depends on perturbations far below any tolerance, the step
//! sizes included. Runs mode I to the end under each stepping and start offset given and prints its
//! completion time, the longest the outer track slipped over 50 % and the summary's figures.
//! (`--mode II` first: mode II.)
//!   cargo run --release -p deepsea_core --example mode_i_sensitivity -- 0.01:0.05:0.1:0:0 0.001:0.001:0.01:0:0.001
//! Each argument: solver.dt_s : solver.miner_cruise_dt_s : solver.pipe_dt_s : solver.miner_step_tolerance_m_s :
//! the miner's lateral start offset (m). Without the offset, the twelve offsets of OFFSETS_M and a count of
//! those that spun: `-- 0.01:0.05:0.1:0` (fixed 0.01 s steps) gives 5 of 12, `-- 0.01:0.05:0.1:3e-5` 0.
//! SENSITIVITY_HOSE_DAMPING_S and SENSITIVITY_PIPE_THETA, if set, override `hose.structural_damping_s` and
//! `solver.pipe_theta` in every run (docs/model.md#structural-damping); SENSITIVITY_MINER_INTEGRATOR
//! ("tr_bdf2") sets `solver.miner_integrator`, SENSITIVITY_MINER_MIN_DT_S `solver.miner_min_dt_s` and
//! SENSITIVITY_MINER_MAX_DT_S `solver.miner_max_dt_s`.
use deepsea_core::physics::CurrentProfile;
use deepsea_core::system::Episode;
use deepsea_core::test_support::{configs_dir, paper_config, SpinWatch, SPIN_S};

fn main() {
    // `--mode II` first runs mode II instead.
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let mode = if args.first().is_some_and(|a| a == "--mode") {
        args.remove(0);
        args.remove(0)
    } else {
        "I".to_string()
    };
    // Four fields (no offset): the twelve offsets of the note's table, and how many of them spun.
    let runs: Vec<(Vec<f64>, bool)> = args
        .iter()
        .flat_map(|arg| {
            let v: Vec<f64> = arg.split(':').map(|x| x.parse().expect("a number")).collect();
            match v.len() {
                5 => vec![(v, false)],
                4 => OFFSETS_M.iter().map(|&o| ([&v[..], &[o]].concat(), true)).collect(),
                _ => panic!("dt:cruise:pipe:tolerance[:lateral], got {arg}"),
            }
        })
        .collect();
    let mut spun = 0;
    let mut in_ensemble = 0;
    for (v, ensemble) in runs {
        let [dt, cruise, pipe, tolerance, lateral] = v[..] else { unreachable!() };
        let mut config = paper_config();
        config.solver.dt_s = dt;
        config.solver.miner_cruise_dt_s = cruise;
        config.solver.pipe_dt_s = pipe;
        config.solver.miner_step_tolerance_m_s = tolerance;
        let from_env = |name: &str| std::env::var(name).ok().map(|v| v.parse::<f64>().expect("a number"));
        if let Some(damping_s) = from_env("SENSITIVITY_HOSE_DAMPING_S") {
            config.hose.structural_damping_s = damping_s;
        }
        if let Some(theta) = from_env("SENSITIVITY_PIPE_THETA") {
            config.solver.pipe_theta = theta;
        }
        if let Ok(name) = std::env::var("SENSITIVITY_MINER_INTEGRATOR") {
            config.solver.miner_integrator = deepsea_core::test_support::miner_integrator(&name);
        }
        if let Some(min_dt_s) = from_env("SENSITIVITY_MINER_MIN_DT_S") {
            config.solver.miner_min_dt_s = Some(min_dt_s);
        }
        if let Some(max_dt_s) = from_env("SENSITIVITY_MINER_MAX_DT_S") {
            config.solver.miner_max_dt_s = Some(max_dt_s);
        }
        let path = deepsea_core::io::env::resolve_path(&mode, 0, Some(&configs_dir())).expect("the mode resolves");
        let mut e =
            Episode::with_offset(&config, path, CurrentProfile::still(), lateral, 0.0).expect("the start converges");
        let mut spin = SpinWatch::default();
        let t = std::time::Instant::now();
        while e.is_running() {
            let c = e.baseline_command();
            e.step(c).expect("the run does not fail");
            spin.observe(&e.system.miner.loads().tracks, e.system.dt_s());
        }
        let longest_s = spin.longest_s;
        let s = deepsea_core::run::evaluate::episode_summary(&e);
        println!(
            "dt {dt} cruise {cruise} pipe {pipe} tolerance {tolerance} offset {lateral:e} m: completed {} in {:.1} s; longest slip > 50 % {longest_s:.1} s; cross-track rms {:.3} m; hose long min {:.0} N, vert max {:.0} N; wall {:.1} s",
            s["path_completed"], s["time_s"].as_f64().unwrap(), s["cross_track_rms_m"].as_f64().unwrap(),
            s["hose_force_long_min_n"].as_f64().unwrap(), s["hose_force_vert_max_n"].as_f64().unwrap(), t.elapsed().as_secs_f64()
        );
        if ensemble {
            in_ensemble += 1;
            spun += usize::from(spin.spun());
            if in_ensemble == OFFSETS_M.len() {
                println!("dt {dt} cruise {cruise} pipe {pipe} tolerance {tolerance}: {spun} of {in_ensemble} starts spun (slip > 50 % for {SPIN_S} s or more)");
                (spun, in_ensemble) = (0, 0);
            }
        }
    }
}

/// The start offsets of the note's table, m.
const OFFSETS_M: [f64; 12] = [5e-4, -5e-4, 1e-3, -1e-3, 2e-3, -2e-3, 3e-3, -3e-3, 5e-3, -5e-3, 1e-2, -1e-2];
