//! Study (not a test): the miner alone, advanced 0.1 s at a time as the coupling does, by backward Euler's
//! and TR-BDF2's adaptive steps (`solver.miner_integrator`) against a converged fixed 0.5 ms backward-Euler
//! reference (itself against 0.25 ms): a straight run from rest, a turn, a counter-rotating pivot and
//! random held commands, in three sediments. Worst position, yaw, slip and thrust differences sampled
//! each second, and the steps, implicit solves and assemblies per 0.1 s.
//!   cargo run --release -p deepsea_core --example miner_integrator_study -- be:3e-5 tr:1e-4 tr:3e-4/0.001/0.1
//! Each argument: `be` or `tr`, the tolerance (m/s), optionally the shortest and longest step (s; default
//! 0.001 and 0.05). `--no-check` skips the 0.25 ms run that checks the reference's convergence.
use std::time::Instant;

use deepsea_core::config::{MinerIntegrator, SystemConfig};
use deepsea_core::physics::{AdaptiveStep, Miner, Seafloor, StepTally, LEFT, RIGHT};
use deepsea_core::test_support::{paper_config, Uniform};

/// Samples every 1 s: x, y, yaw (deg), slip left, slip right, thrust left, thrust right (N), slip
/// velocity (belt minus ground speed) left, right (m/s), belt speed left, right (m/s).
type Sample = [f64; 11];

struct Run {
    samples: Vec<Sample>,
    steps: u64,
    solves: u64,
    assemblies: u64,
    start_assemblies: u64,
    iterations: u64,
    wall_s: f64,
}

fn sample(m: &Miner) -> Sample {
    let s = m.state;
    let (_, _, yaw) = s.orientation.euler_angles();
    let t = m.loads().tracks;
    let slip_velocity = |k: usize| s.track_speed_m_s[k] - t[k].ground_speed_m_s;
    [
        s.position_m.x,
        s.position_m.y,
        yaw.to_degrees(),
        t[LEFT].slip,
        t[RIGHT].slip,
        t[LEFT].thrust_n,
        t[RIGHT].thrust_n,
        slip_velocity(LEFT),
        slip_velocity(RIGHT),
        s.track_speed_m_s[LEFT],
        s.track_speed_m_s[RIGHT],
    ]
}

fn run(c: &SystemConfig, commands: &[[f64; 2]], stepping: &Stepping) -> Run {
    let f = Seafloor::flat_at_depth(c.water.depth_m);
    let mut m = Miner::new(c);
    let clock = Instant::now();
    let mut samples = Vec::new();
    for cmd in commands {
        match stepping {
            Stepping::Fixed(dt) => {
                for _ in 0..(1.0 / dt).round() as usize {
                    m.step(&f, *cmd, *dt).expect("finite");
                }
            }
            Stepping::Adaptive(integrator, control) => {
                m.integrator = *integrator;
                let mut tally = StepTally::default();
                for _ in 0..10 {
                    m.advance(&f, *cmd, 0.1, control, &mut tally).expect("finite");
                }
            }
        }
        samples.push(sample(&m));
    }
    Run {
        samples,
        steps: m.adaptive_steps_accepted + m.adaptive_steps_rejected,
        solves: m.tr_bdf2_solves,
        assemblies: m.tr_bdf2_assemblies,
        start_assemblies: m.tr_bdf2_start_assemblies,
        iterations: m.tr_bdf2_iterations,
        wall_s: clock.elapsed().as_secs_f64(),
    }
}

/// Worst position (m), yaw (deg), slip (where the belt runs at 0.05 m/s or more), thrust (N) and slip
/// velocity (m/s) differences.
fn worst(a: &[Sample], r: &[Sample]) -> [f64; 5] {
    let mut w = [0.0f64; 5];
    let dump = std::env::var("STUDY_DUMP").is_ok();
    for (k, (a, r)) in a.iter().zip(r).enumerate() {
        if dump {
            println!("  t {} a {:?} r {:?}", k + 1, a, r);
        }
        w[0] = w[0].max((a[0] - r[0]).hypot(a[1] - r[1]));
        let turn = (a[2] - r[2]).rem_euclid(360.0);
        w[1] = w[1].max(turn.min(360.0 - turn));
        for k in 0..2 {
            // Slip is a ratio to the belt speed: not compared where the belt passes through rest.
            if r[9 + k].abs() >= 0.05 {
                w[2] = w[2].max((a[3 + k] - r[3 + k]).abs());
            }
            w[3] = w[3].max((a[5 + k] - r[5 + k]).abs());
            w[4] = w[4].max((a[7 + k] - r[7 + k]).abs());
        }
    }
    w
}

enum Stepping {
    Fixed(f64),
    Adaptive(MinerIntegrator, AdaptiveStep),
}

fn main() {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let check = !args.iter().any(|a| a == "--no-check");
    args.retain(|a| a != "--no-check");
    let steppings: Vec<(String, Stepping)> = args
        .iter()
        .map(|a| {
            let (kind, rest) = a.split_once(':').expect("be:TOL or tr:TOL[/MIN/MAX]");
            let v: Vec<f64> = rest.split('/').map(|x| x.parse().expect("a number")).collect();
            let integrator = match kind {
                "be" => MinerIntegrator::BackwardEuler,
                "tr" => MinerIntegrator::TrBdf2,
                _ => panic!("be or tr, got {kind}"),
            };
            let control = AdaptiveStep {
                tolerance_m_s: v[0],
                min_dt_s: v.get(1).copied().unwrap_or(0.001),
                max_dt_s: v.get(2).copied().unwrap_or(0.05),
            };
            (a.clone(), Stepping::Adaptive(integrator, control))
        })
        .collect();

    let mut cases: Vec<(&str, Vec<[f64; 2]>)> = Vec::new();
    cases.push(("straight", vec![[0.5, 0.5]; 40]));
    let mut turn = vec![[0.5, 0.5]; 10];
    turn.extend(vec![[0.3, 0.5]; 60]);
    cases.push(("turn", turn));
    let mut pivot = vec![[0.5, 0.5]; 10];
    pivot.extend(vec![[-0.3, 0.3]; 60]);
    cases.push(("pivot", pivot));
    let mut uniform = Uniform(0x9e3779b97f4a7c15);
    cases.push(("random", (0..120).map(|_| [0.6 * uniform.sample(), 0.6 * uniform.sample()]).collect()));

    let sediments: [(&str, f64, f64); 3] = [("paper", 4000.0, 5.0), ("soft", 3000.0, 4.0), ("weak", 300.0, 5.0)];
    // STUDY_ONLY="turn paper" (a case and a sediment) runs that one alone.
    let only = std::env::var("STUDY_ONLY").ok();
    let picked = |case: &str, sediment: &str| only.as_ref().is_none_or(|o| *o == format!("{case} {sediment}"));
    println!("case     sediment stepping            pos_m    yaw_deg  slip     thrust_N  slip_m_s steps/0.1s solves/0.1s asm/0.1s (starts) newton/0.1s wall_s");
    for (sediment, cohesion_pa, phi_deg) in sediments {
        let mut c = paper_config();
        c.sediment.cohesion_pa = cohesion_pa;
        c.sediment.phi_deg = phi_deg;
        for (case, commands) in cases.iter().filter(|(case, _)| picked(case, sediment)) {
            let reference = run(&c, commands, &Stepping::Fixed(0.0005));
            let per_0_1_s = commands.len() as f64 * 10.0;
            if check {
                let finer = run(&c, commands, &Stepping::Fixed(0.00025));
                let w = worst(&reference.samples, &finer.samples);
                println!(
                    "{case:8} {sediment:8} {:19} {:8.5} {:8.5} {:8.6} {:9.2} {:8.6}  (0.5 ms against 0.25 ms)",
                    "reference", w[0], w[1], w[2], w[3], w[4]
                );
            }
            for (name, stepping) in &steppings {
                let r = run(&c, commands, stepping);
                let w = worst(&r.samples, &reference.samples);
                println!(
                    "{case:8} {sediment:8} {name:19} {:8.5} {:8.5} {:8.6} {:9.2} {:8.6}  {:9.2} {:11.2} {:8.2} ({:6.2}) {:10.2} {:6.2}",
                    w[0],
                    w[1],
                    w[2],
                    w[3],
                    w[4],
                    r.steps as f64 / per_0_1_s,
                    r.solves as f64 / per_0_1_s,
                    r.assemblies as f64 / per_0_1_s,
                    r.start_assemblies as f64 / per_0_1_s,
                    r.iterations as f64 / per_0_1_s,
                    r.wall_s
                );
            }
        }
    }
}
