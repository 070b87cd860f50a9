//! Study (not a test): the miner alone under held commands at several steps, fixed or adaptive, against a
//! 0.5 ms run: worst position, yaw and thrust differences sampled each second, and the steps taken.
//!   cargo run --release -p deepsea_core --example miner_step_study -- 0.01 0.02 a3e-5/0.001
use deepsea_core::physics::{AdaptiveStep, Miner, Seafloor, StepTally, LEFT, RIGHT};
use deepsea_core::test_support::{paper_config, Uniform};

/// Samples every 1 s: x, y, yaw, thrust left, thrust right.
fn run(commands: &[[f64; 2]], dt: f64, adaptive: Option<AdaptiveStep>) -> (Vec<[f64; 5]>, u64) {
    let c = paper_config();
    let f = Seafloor::flat_at_depth(c.water.depth_m);
    let mut m = Miner::new(&c);
    let per = (1.0 / dt).round() as usize;
    let mut out = Vec::new();
    let mut steps = 0u64;
    for cmd in commands {
        match adaptive {
            Some(control) => {
                // As the coupling calls it: one pipeline step of 0.1 s at a time.
                let mut tally = StepTally::default();
                for _ in 0..10 {
                    m.advance(&f, *cmd, 0.1, &control, &mut tally).expect("finite");
                }
            }
            None => {
                for _ in 0..per {
                    m.step(&f, *cmd, dt).expect("finite");
                }
                steps += per as u64;
            }
        }
        let s = m.state;
        let (_, _, yaw) = s.orientation.euler_angles();
        out.push([
            s.position_m.x,
            s.position_m.y,
            yaw.to_degrees(),
            m.loads().tracks[LEFT].thrust_n,
            m.loads().tracks[RIGHT].thrust_n,
        ]);
    }
    (out, steps + m.adaptive_steps_accepted + m.adaptive_steps_rejected)
}

fn main() {
    let mut cases: Vec<(&str, Vec<[f64; 2]>)> = Vec::new();
    let mut turn = vec![[0.5, 0.5]; 10];
    turn.extend(vec![[0.3, 0.5]; 90]);
    cases.push(("turn 0.3/0.5", turn));
    let mut counter = vec![[0.5, 0.5]; 10];
    counter.extend(vec![[-0.3, 0.3]; 60]);
    counter.extend(vec![[0.5, 0.5]; 30]);
    cases.push(("counter-rotate", counter));
    let mut relay = Vec::new();
    for k in 0..200 {
        relay.push(if (k / 5) % 2 == 0 { [0.5, 0.45] } else { [0.45, 0.5] });
    }
    cases.push(("relay 5 s", relay));
    for seed in 1..=3u64 {
        let mut uniform = Uniform(0x9e3779b97f4a7c15u64 ^ seed);
        // The env's direct actions: each track in [-max, max], held for the 1 s control step.
        let cmds: Vec<[f64; 2]> = (0..200).map(|_| [0.6 * uniform.sample(), 0.6 * uniform.sample()]).collect();
        cases.push((["random 1", "random 2", "random 3"][seed as usize - 1], cmds));
    }
    // "0.01" a fixed step; "a3e-4" adaptive from 0.01 to 0.05 s with that tolerance, "a3e-5/0.001" from 0.001 s.
    let steppings: Vec<(String, f64, Option<AdaptiveStep>)> = std::env::args()
        .skip(1)
        .map(|a| match a.strip_prefix('a') {
            Some(t) => {
                let (tol, min) = t.split_once('/').unwrap_or((t, "0.01"));
                (
                    a.clone(),
                    0.01,
                    Some(AdaptiveStep {
                        min_dt_s: min.parse().unwrap(),
                        max_dt_s: 0.05,
                        tolerance_m_s: tol.parse().unwrap(),
                    }),
                )
            }
            None => (a.clone(), a.parse().unwrap(), None),
        })
        .collect();
    for (name, cmds) in &cases {
        let (reference, _) = run(cmds, 0.0005, None);
        for (label, dt, adaptive) in &steppings {
            let (r, steps) = run(cmds, *dt, *adaptive);
            let (mut pos, mut yaw, mut thrust) = (0.0f64, 0.0f64, 0.0f64);
            for (a, b) in r.iter().zip(&reference) {
                pos = pos.max((a[0] - b[0]).hypot(a[1] - b[1]));
                let mut dy = (a[2] - b[2]).abs();
                if dy > 180.0 {
                    dy = 360.0 - dy;
                }
                yaw = yaw.max(dy);
                thrust = thrust.max((a[3] - b[3]).abs()).max((a[4] - b[4]).abs());
            }
            let last = r.last().unwrap();
            let lref = reference.last().unwrap();
            println!("{name:15} {label:>7} {steps:6} steps: worst position {pos:8.4} m, yaw {yaw:7.3} deg, thrust {thrust:8.0} N; end ({:.2}, {:.2}) ref ({:.2}, {:.2})", last[0], last[1], lref[0], lref[1]);
        }
    }
}
