//! The miner against independent references: the closed forms of docs/model.md#miner-closed-forms,
//! hand-computed resistances, kinematic turning, mirror symmetry and a converged small-step run.

use deepsea_core::config::SystemConfig;
use deepsea_core::physics::Seafloor;
use deepsea_core::physics::{AdaptiveStep, Miner, StepTally, LEFT, RIGHT};
use deepsea_core::run::validation;
use deepsea_core::test_support::{paper_config, Uniform};

fn config_with_elements(n: u32) -> SystemConfig {
    let mut c = paper_config();
    c.miner.elements_per_track = n;
    c
}

fn floor(c: &SystemConfig) -> Seafloor {
    Seafloor::flat_at_depth(c.water.depth_m)
}

fn run(miner: &mut Miner, floor: &Seafloor, command: [f64; 2], seconds: f64, dt: f64) {
    let steps = (seconds / dt).round() as usize;
    for _ in 0..steps {
        miner.step(floor, command, dt).expect("the run stays finite");
    }
}

// The closed-form cases (static sinkage, pitch trim, thrust against slip, the steady straight run's
// balance and slip) live in `deepsea_core::run::validation` with their tolerances, so that `deepsea validate`
// reports the same rows these tests assert.

#[test]
fn static_sinkage_matches_closed_form() {
    validation::static_sinkage(&paper_config()).unwrap().assert_passed();
}

#[test]
fn pitch_trim_balances_the_weight_moment() {
    validation::pitch_trim(&paper_config()).unwrap().assert_passed();
}

#[test]
fn thrust_against_slip_converges_to_closed_form() {
    validation::thrust_slip(&paper_config()).unwrap().assert_passed();
}

#[test]
fn straight_run_settles_where_thrust_equals_resistance() {
    validation::steady_straight_run(&paper_config()).unwrap().assert_passed();
}

struct TurnResult {
    x: f64,
    y: f64,
    yaw: f64,
    yaw_rate: f64,
    speed: f64,
}

fn turn(c: &SystemConfig, left: f64, right: f64, dt: f64) -> TurnResult {
    let f = floor(c);
    let mut miner = Miner::new(c);
    run(&mut miner, &f, [0.5, 0.5], 10.0, dt);
    run(&mut miner, &f, [left, right], 90.0, dt);
    let s = miner.state;
    let (_, _, yaw) = s.orientation.euler_angles();
    let rate = (s.orientation.to_rotation_matrix() * s.angular_velocity_rad_s).z;
    TurnResult { x: s.position_m.x, y: s.position_m.y, yaw, yaw_rate: rate, speed: s.velocity_m_s.xy().norm() }
}

#[test]
fn skid_steer_turn_has_right_sign_radius_and_mirror() {
    let c = paper_config();
    let (inner, outer) = (0.3, 0.5);
    let kinematic_radius = 3.5 / 2.0 * (outer + inner) / (outer - inner);
    let left_turn = turn(&c, inner, outer, c.solver.dt_s);
    assert!(left_turn.yaw_rate > 0.0, "right track faster turns left (counter-clockwise)");
    assert!(left_turn.y > 0.0);
    let radius = left_turn.speed / left_turn.yaw_rate;
    println!("steady turn radius {radius:.2} m vs kinematic {kinematic_radius:.2} m");
    assert!(radius > kinematic_radius, "slip widens the turn: {radius} vs {kinematic_radius}");

    let right_turn = turn(&c, outer, inner, c.solver.dt_s);
    assert!(right_turn.yaw_rate < 0.0);
    let mirror = [
        (left_turn.x - right_turn.x).abs(),
        (left_turn.y + right_turn.y).abs(),
        (left_turn.yaw + right_turn.yaw).abs(),
        (left_turn.yaw_rate + right_turn.yaw_rate).abs(),
    ];
    println!("mirror differences {mirror:?}");
    assert!(mirror.iter().all(|d| *d <= 1e-12), "swapping the tracks mirrors the trajectory: {mirror:?}");
}

#[test]
fn default_step_agrees_with_converged_small_step_run() {
    let c = paper_config();
    let coarse = turn(&c, 0.3, 0.5, c.solver.dt_s);
    let fine = turn(&c, 0.3, 0.5, 0.0005);
    let finer = turn(&c, 0.3, 0.5, 0.00025);
    // The reference is converged: halving its step changes nothing visible.
    assert!((fine.x - finer.x).hypot(fine.y - finer.y) < 0.01);
    let position_error = (coarse.x - fine.x).hypot(coarse.y - fine.y);
    let yaw_error = (coarse.yaw - fine.yaw).abs().to_degrees();
    println!("default step vs 0.5 ms after 100 s of turning: position {position_error:.4} m, yaw {yaw_error:.4} deg");
    assert!(position_error < 0.05, "position error {position_error}");
    assert!(yaw_error < 0.1, "yaw error {yaw_error}");
}

#[test]
fn four_hundred_elements_run_and_match_eight_on_a_straight() {
    let mut results = Vec::new();
    for n in [8, 400] {
        let c = config_with_elements(n);
        let f = floor(&c);
        let mut miner = Miner::new(&c);
        run(&mut miner, &f, [0.5, 0.5], 30.0, c.solver.dt_s);
        assert_eq!(miner.loads().elements.len(), 2 * n as usize);
        results.push(miner.state.position_m.x);
    }
    assert!((results[0] - results[1]).abs() < 0.01, "{results:?}");
}

/// Thrust of the left track and x every 0.5 s through start, stop and reverse.
fn stop_and_reverse(c: &SystemConfig, dt: f64) -> Vec<(f64, f64)> {
    let f = floor(c);
    let mut miner = Miner::new(c);
    let per_sample = (0.5 / dt).round() as usize;
    let mut out = Vec::new();
    for sample in 0..120 {
        let t = sample as f64 * 0.5;
        let command = if t < 20.0 {
            [0.5, 0.5]
        } else if t < 40.0 {
            [0.0, 0.0]
        } else {
            [-0.3, -0.3]
        };
        for _ in 0..per_sample {
            let info = miner.step(&f, command, dt).unwrap();
            assert!(info.converged, "every implicit solve converges (t = {t})");
        }
        out.push((miner.state.position_m.x, miner.loads().tracks[LEFT].thrust_n));
    }
    out
}

#[test]
fn braking_to_rest_and_reversing_match_a_converged_small_step_run() {
    // Braking crosses the traction peak and crawls to rest, where the traction's slope grows as 1/speed:
    // the regime where a single linearised step chatters.
    let c = paper_config();
    let coarse = stop_and_reverse(&c, c.solver.dt_s);
    let fine = stop_and_reverse(&c, 0.0005);
    let mut worst_thrust: f64 = 0.0;
    let mut worst_x: f64 = 0.0;
    for ((xc, tc), (xf, tf)) in coarse.iter().zip(&fine) {
        worst_thrust = worst_thrust.max((tc - tf).abs());
        worst_x = worst_x.max((xc - xf).abs());
    }
    println!("start/stop/reverse, default step vs 0.5 ms: worst thrust difference {worst_thrust:.1} N, worst x {worst_x:.4} m");
    // Thrusts here range over ±13 kN; 500 N is a few % of that.
    assert!(worst_thrust < 500.0, "{worst_thrust}");
    assert!(worst_x < 0.01, "{worst_x}");
}

/// Newton's stopping tolerance on the velocities (physics/miner/integrator.rs, 1e-5 m/s): a speed is only known to this.
const VELOCITY_RESOLUTION_M_S: f64 = 1e-5;

/// How a run starts: at rest, or cruising straight at the commands' mean with the belts at their commands.
#[derive(Clone, Copy, Debug)]
enum Start {
    Rest,
    Cruise,
}

/// Steps the miner on flat ground with fixed commands and calls `each` with its forward ground speed and
/// the loads after every step.
fn drive(
    c: &SystemConfig,
    command: [f64; 2],
    start: Start,
    seconds: f64,
    mut each: impl FnMut(f64, &deepsea_core::physics::MinerLoads),
) {
    let f = floor(c);
    let mut miner = Miner::new(c);
    if let Start::Cruise = start {
        let mean = 0.5 * (command[LEFT] + command[RIGHT]);
        miner.state.track_speed_m_s = command;
        miner.state.velocity_m_s = nalgebra::Vector3::new(mean, 0.0, 0.0);
    }
    let dt = c.solver.dt_s;
    for _ in 0..(seconds / dt).round() as usize {
        miner.step(&f, command, dt).expect("the run stays finite");
        let forward = miner.state.orientation * nalgebra::Vector3::x();
        each(miner.state.velocity_m_s.dot(&forward), miner.loads());
    }
}

/// On a weak sediment the belts spin past the shear peak; an internal resistance acting with the belt's
/// sign would drive the miner backwards (to -0.19 m/s at slip 1.48). A resistance can only take energy
/// out of the body's motion, so over a grid of sediments and commands (both belts the same way), from
/// rest and from cruise, the ground speed never opposes both commands, and the resistances' summed power
/// on the body is never positive.
#[test]
fn resistances_never_drive_the_miner() {
    let cohesions_pa = [100.0, 300.0, 1000.0, 6000.0];
    let phis_deg = [2.0, 10.0, 30.0];
    let k_rs = [0.2, 0.6, 0.99];
    let commands: [[f64; 2]; 4] = [[0.4, 0.4], [-0.4, -0.4], [1.0, 0.2], [0.05, 0.05]];
    let (mut runs, mut samples, mut worst_speed, mut worst_power) = (0, 0, f64::INFINITY, f64::NEG_INFINITY);
    for &cohesion in &cohesions_pa {
        for &phi in &phis_deg {
            for &k_r in &k_rs {
                let mut c = paper_config();
                c.sediment.cohesion_pa = cohesion;
                c.sediment.phi_deg = phi;
                c.sediment.k_r = k_r;
                for &command in &commands {
                    let sign = command[LEFT].signum();
                    for start in [Start::Rest, Start::Cruise] {
                        runs += 1;
                        drive(&c, command, start, 12.0, |speed, loads| {
                            samples += 1;
                            worst_speed = worst_speed.min(speed * sign);
                            worst_power = worst_power.max(loads.resistance_power_w);
                            assert!(
                                speed * sign >= -VELOCITY_RESOLUTION_M_S,
                                "c {cohesion} Pa, phi {phi} deg, K_r {k_r}, command {command:?} from {start:?}: ground speed {speed} m/s"
                            );
                            // Exactly non-positive term by term; round-off of the sum is all that may show.
                            assert!(
                                loads.resistance_power_w <= 1e-9,
                                "c {cohesion} Pa, phi {phi} deg, K_r {k_r}, command {command:?} from {start:?}: resistance power {} W",
                                loads.resistance_power_w
                            );
                        });
                    }
                }
            }
        }
    }
    println!(
        "{runs} runs, {samples} samples: ground speed along the commands >= {worst_speed:.3e} m/s, resistance power <= {worst_power:.3e} W"
    );
}

/// The weak-sediment case: 300 Pa cohesion, both belts at 0.4 m/s. Past the shear peak the thrust falls to
/// K_r of the soil's strength, below the resistances; the miner must then stand still with slipping belts
/// (slip 1), not creep backwards.
#[test]
fn weak_sediment_with_spinning_belts_stays_put() {
    let mut c = paper_config();
    c.sediment.cohesion_pa = 300.0;
    let mut last = (0.0, 0.0);
    drive(&c, [0.4, 0.4], Start::Rest, 60.0, |speed, loads| last = (speed, loads.tracks[LEFT].slip));
    println!("after 60 s: ground speed {:.3e} m/s, slip {:.4}", last.0, last.1);
    assert!(last.0 >= -VELOCITY_RESOLUTION_M_S, "ground speed {}", last.0);
    assert!(last.1 <= 1.0 + VELOCITY_RESOLUTION_M_S / 0.4, "slip {} beyond 1 means going backwards", last.1);
}

/// The coupled miner's adaptive steps (`solver.miner_step_tolerance_m_s`, from `miner_min_dt_s` to
/// `miner_cruise_dt_s`, as the coupling calls them: one 0.1 s pipeline step at a time) against a converged
/// 0.5 ms run: a steady turn, a counter-rotation, and commands that change every second as an untrained
/// policy's do. Tolerances are the fixed default step's test's (0.05 m, 0.1 deg after a 100 s turn), and
/// for the random commands 0.05 m and 0.5 deg (a tenth of a track's width; the fixed 0.01 s step is off by
/// 0.02 m and 0.34 deg there).
#[test]
fn adaptive_steps_agree_with_a_converged_small_step_run() {
    let c = paper_config();
    let control = AdaptiveStep::from_solver(&c.solver).expect("the default adapts");
    let f = floor(&c);
    // Each command held for 1 s; (x, y, yaw) after each.
    let trajectory = |commands: &[[f64; 2]], fixed_dt: Option<f64>| {
        let mut miner = Miner::new(&c);
        let mut tally = StepTally::default();
        commands
            .iter()
            .map(|command| {
                match fixed_dt {
                    Some(dt) => run(&mut miner, &f, *command, 1.0, dt),
                    None => (0..10).for_each(|_| miner.advance(&f, *command, 0.1, &control, &mut tally).unwrap()),
                }
                let s = miner.state;
                (s.position_m.x, s.position_m.y, s.orientation.euler_angles().2)
            })
            .collect::<Vec<_>>()
    };
    let mut uniform = Uniform(0x9e3779b97f4a7c15);
    let random: Vec<[f64; 2]> = (0..120).map(|_| [0.6 * uniform.sample(), 0.6 * uniform.sample()]).collect();
    let turn: Vec<[f64; 2]> = std::iter::repeat_n([0.5, 0.5], 10).chain(std::iter::repeat_n([0.3, 0.5], 90)).collect();
    let counter: Vec<[f64; 2]> =
        std::iter::repeat_n([0.5, 0.5], 10).chain(std::iter::repeat_n([-0.3, 0.3], 60)).collect();
    for (name, commands, position_tolerance_m, yaw_tolerance_deg) in [
        ("steady turn", &turn, 0.05, 0.1),
        ("counter-rotation", &counter, 0.05, 0.1),
        ("random commands", &random, 0.05, 0.5),
    ] {
        let adaptive = trajectory(commands, None);
        let reference = trajectory(commands, Some(0.0005));
        let (mut position_m, mut yaw_deg) = (0.0f64, 0.0f64);
        for (a, r) in adaptive.iter().zip(&reference) {
            position_m = position_m.max((a.0 - r.0).hypot(a.1 - r.1));
            let turn = (a.2 - r.2).rem_euclid(std::f64::consts::TAU);
            yaw_deg = yaw_deg.max(turn.min(std::f64::consts::TAU - turn).to_degrees());
        }
        println!("{name}: adaptive steps against 0.5 ms, worst position {position_m:.4} m, yaw {yaw_deg:.3} deg");
        assert!(position_m < position_tolerance_m, "{name}: position {position_m} m");
        assert!(yaw_deg < yaw_tolerance_deg, "{name}: yaw {yaw_deg} deg");
    }
}

/// `solver.miner_integrator = "tr_bdf2"`'s adaptive steps (the paper's tolerance, 1 ms to 0.1 s, one 0.1 s
/// pipeline step at a time as the coupling calls them) against a converged fixed 0.5 ms backward-Euler run,
/// sampled each second: a straight run from rest, a steady turn and a counter-rotating pivot in the
/// paper's sediment, a softer one (3 kPa, 4 deg) and a weak one (300 Pa), and random held commands. The
/// bars are the existing integrator tests': 0.05 m and 0.1 deg, 500 N of thrust, and 0.01 of slip where
/// the belt runs at 0.05 m/s or more; under random commands position and yaw alone, 0.05 m and 0.5 deg,
/// as for the backward-Euler adaptive steps (a track past the traction peak leaves the reference's thrust
/// unconverged by kN, and a belt skidding at a slip of 3.6 magnifies the slip's error: the default steps
/// miss 0.01 there too). The reference is first checked against 0.25 ms to a tenth of each bar.
#[test]
fn tr_bdf2_steps_agree_with_a_converged_small_step_run() {
    use deepsea_core::config::MinerIntegrator;
    let mut uniform = Uniform(0x9e3779b97f4a7c15);
    let random: Vec<[f64; 2]> = (0..120).map(|_| [0.6 * uniform.sample(), 0.6 * uniform.sample()]).collect();
    let straight = vec![[0.5, 0.5]; 40];
    let turn: Vec<[f64; 2]> = std::iter::repeat_n([0.5, 0.5], 10).chain(std::iter::repeat_n([0.3, 0.5], 60)).collect();
    let pivot: Vec<[f64; 2]> =
        std::iter::repeat_n([0.5, 0.5], 10).chain(std::iter::repeat_n([-0.3, 0.3], 60)).collect();
    // (x, y, yaw, slip left, slip right, thrust left, thrust right, belt left, belt right) after each command.
    let trajectory = |c: &SystemConfig, commands: &[[f64; 2]], fixed_dt: Option<f64>| {
        let f = floor(c);
        let mut miner = Miner::new(c);
        let mut control = AdaptiveStep::from_solver(&c.solver).expect("the default adapts");
        control.max_dt_s = 0.1;
        miner.integrator = MinerIntegrator::TrBdf2;
        let mut tally = StepTally::default();
        commands
            .iter()
            .map(|command| {
                match fixed_dt {
                    Some(dt) => run(&mut miner, &f, *command, 1.0, dt),
                    None => (0..10).for_each(|_| miner.advance(&f, *command, 0.1, &control, &mut tally).unwrap()),
                }
                let s = miner.state;
                let t = miner.loads().tracks;
                [
                    s.position_m.x,
                    s.position_m.y,
                    s.orientation.euler_angles().2,
                    t[LEFT].slip,
                    t[RIGHT].slip,
                    t[LEFT].thrust_n,
                    t[RIGHT].thrust_n,
                    s.track_speed_m_s[LEFT],
                    s.track_speed_m_s[RIGHT],
                ]
            })
            .collect::<Vec<_>>()
    };
    // Worst position (m), yaw (deg), slip and thrust (N).
    let worst = |a: &[[f64; 9]], r: &[[f64; 9]]| {
        let mut w = [0.0f64; 4];
        for (a, r) in a.iter().zip(r) {
            w[0] = w[0].max((a[0] - r[0]).hypot(a[1] - r[1]));
            let turn = (a[2] - r[2]).rem_euclid(std::f64::consts::TAU);
            w[1] = w[1].max(turn.min(std::f64::consts::TAU - turn).to_degrees());
            for k in 0..2 {
                if r[7 + k].abs() >= 0.05 {
                    w[2] = w[2].max((a[3 + k] - r[3 + k]).abs());
                }
                w[3] = w[3].max((a[5 + k] - r[5 + k]).abs());
            }
        }
        w
    };
    for (sediment, cohesion_pa, phi_deg) in [("paper", 4000.0, 5.0), ("soft", 3000.0, 4.0), ("weak", 300.0, 5.0)] {
        let mut c = paper_config();
        c.sediment.cohesion_pa = cohesion_pa;
        c.sediment.phi_deg = phi_deg;
        for (case, commands, bars) in [
            ("straight", &straight, [0.05, 0.1, 0.01, 500.0]),
            ("turn", &turn, [0.05, 0.1, 0.01, 500.0]),
            ("pivot", &pivot, [0.05, 0.1, 0.01, 500.0]),
            ("random", &random, [0.05, 0.5, f64::INFINITY, f64::INFINITY]),
        ] {
            let reference = trajectory(&c, commands, Some(0.0005));
            let converged = worst(&reference, &trajectory(&c, commands, Some(0.00025)));
            for k in 0..4 {
                assert!(converged[k] < 0.1 * bars[k], "{case}, {sediment}: reference unconverged {converged:?}");
            }
            let error = worst(&trajectory(&c, commands, None), &reference);
            println!("{case}, {sediment}: TR-BDF2 against 0.5 ms: position {:.5} m, yaw {:.4} deg, slip {:.5}, thrust {:.1} N", error[0], error[1], error[2], error[3]);
            for k in 0..4 {
                assert!(error[k] < bars[k], "{case}, {sediment}: {error:?} against bars {bars:?}");
            }
        }
    }
}

/// TR-BDF2 with the pose formed from its stages is second order as a whole: at fixed steps (a tolerance
/// no step fails) halving the step cuts the error of position and yaw after a turn by about four, where a
/// first-order scheme would halve it. The error is measured against the same scheme at a quarter of the
/// shorter step (its own error a 16th of that step's); a ratio over 3 is asked, from 0.02 to 0.01 s: from
/// 0.04 to 0.02 s the yaw's ratio is 2.8, not yet in the asymptotic range (5.0 for position).
#[test]
fn tr_bdf2_fixed_steps_converge_at_second_order() {
    use deepsea_core::config::MinerIntegrator;
    let c = paper_config();
    let f = floor(&c);
    let end = |dt_s: f64| {
        let mut miner = Miner::new(&c);
        miner.integrator = MinerIntegrator::TrBdf2;
        let control = AdaptiveStep { min_dt_s: dt_s, max_dt_s: dt_s, tolerance_m_s: 1e9 };
        let mut tally = StepTally::default();
        for (command, seconds) in [([0.5, 0.5], 10), ([0.3, 0.5], 20)] {
            for _ in 0..seconds * 10 {
                miner.advance(&f, command, 0.1, &control, &mut tally).unwrap();
            }
        }
        let s = miner.state;
        (s.position_m.xy(), s.orientation.euler_angles().2)
    };
    let reference = end(0.0025);
    let error = |dt_s: f64| {
        let (p, yaw) = end(dt_s);
        ((p - reference.0).norm(), (yaw - reference.1).abs())
    };
    let (coarse, fine) = (error(0.02), error(0.01));
    println!("TR-BDF2 fixed steps, 0.02 s: {coarse:?}, 0.01 s: {fine:?} (position m, yaw rad)");
    assert!(coarse.0 / fine.0 > 3.0, "position: {coarse:?} against {fine:?}");
    assert!(coarse.1 / fine.1 > 3.0, "yaw: {coarse:?} against {fine:?}");
}

/// TR-BDF2's steps keep the model's mirror symmetry: swapping the tracks' commands mirrors a turn to
/// round-off, as backward Euler's fixed steps do (`skid_steer_turn_has_right_sign_radius_and_mirror`).
#[test]
fn tr_bdf2_steps_mirror_when_the_tracks_swap() {
    use deepsea_core::config::MinerIntegrator;
    let c = paper_config();
    let f = floor(&c);
    let mut control = AdaptiveStep::from_solver(&c.solver).expect("the default adapts");
    control.max_dt_s = 0.1;
    let turn = |left: f64, right: f64| {
        let mut miner = Miner::new(&c);
        miner.integrator = MinerIntegrator::TrBdf2;
        let mut tally = StepTally::default();
        for (command, seconds) in [([0.5, 0.5], 10), ([left, right], 60)] {
            for _ in 0..seconds * 10 {
                miner.advance(&f, command, 0.1, &control, &mut tally).unwrap();
            }
        }
        let s = miner.state;
        [s.position_m.x, s.position_m.y, s.orientation.euler_angles().2, s.angular_velocity_rad_s.z]
    };
    let (left, right) = (turn(0.3, 0.5), turn(0.5, 0.3));
    let mirror = [
        (left[0] - right[0]).abs(),
        (left[1] + right[1]).abs(),
        (left[2] + right[2]).abs(),
        (left[3] + right[3]).abs(),
    ];
    println!("TR-BDF2 mirror differences {mirror:?}");
    assert!(mirror.iter().all(|d| *d <= 1e-12), "swapping the tracks mirrors the trajectory: {mirror:?}");
}
