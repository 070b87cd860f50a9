//! The miner against independent references: MODEL.md §1's closed forms, hand-computed resistances,
//! kinematic turning, mirror symmetry and a converged small-step run.

use std::f64::consts::{E, PI};

use deepsea_core::config::SystemConfig;
use deepsea_core::miner::{Miner, LEFT, RIGHT};
use deepsea_core::terrain::Seafloor;
use deepsea_core::test_support::paper_config;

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

// Table values by hand: W = 11.7 t · 9.81, D = 1.7 m, L1 = 6.2 m.
const WEIGHT_IN_WATER_N: f64 = 11_700.0 * 9.81;
const D: f64 = 1.7;
const L1: f64 = 6.2;
const N_EXP: f64 = 0.56;
const BEKKER: f64 = 1600.0 / 1.7 + 77_000.0;

/// MODEL.md §1: z0 = (W / (2 D L1 (k_c/D + k_phi)))^(1/n), about 8.6 mm.
fn closed_form_static_sinkage() -> f64 {
    (WEIGHT_IN_WATER_N / (2.0 * D * L1 * BEKKER)).powf(1.0 / N_EXP)
}

#[test]
fn static_sinkage_matches_closed_form() {
    let z0 = closed_form_static_sinkage();
    assert!((z0 - 0.0086).abs() < 0.0001, "MODEL.md quotes about 8.6 mm: {z0}");
    for n in [8, 400] {
        let c = config_with_elements(n);
        let f = floor(&c);
        let mut miner = Miner::new(&c);
        // Start 5 mm high so the miner really has to settle onto the soil.
        miner.state.position_m.z += 0.005;
        run(&mut miner, &f, [0.0, 0.0], 20.0, c.solver.dt_s);
        let loads = miner.loads();
        let err = loads.mean_sinkage_m / z0 - 1.0;
        println!("N = {n}: mean sinkage {:.6} m vs closed form {z0:.6} m ({:+.3} %)", loads.mean_sinkage_m, 100.0 * err);
        assert!(err.abs() < 0.01, "N = {n}: sinkage error {err}");
        let total: f64 = loads.tracks.iter().map(|t| t.load_n).sum();
        assert!((total / WEIGHT_IN_WATER_N - 1.0).abs() < 1e-4, "soil carries the weight: {total}");
        assert!(miner.state.velocity_m_s.norm() < 1e-5, "settled: {:?}", miner.state.velocity_m_s);
    }
}

/// Pitch trim from the continuous moment balance, in closed form. Sinkage along the track is
/// h + s·sin θ (θ the pitch, positive nose down, s from the mass centre, rear at -3.0 m, front at 3.2 m);
/// vertical balance 2 D K ∫ (h + s sin θ)^n ds = W, moment balance ∫ (s cos θ - H2 sin θ)(…)^n ds = 0.
fn closed_form_pitch_trim() -> (f64, f64) {
    let (rear, front, h2) = (-3.0, 3.2, 0.9);
    // ∫ (a + b s)^n ds and ∫ s (a + b s)^n ds in closed form.
    let force = |a: f64, b: f64| {
        let u = |s: f64| (a + b * s).powf(N_EXP + 1.0) / ((N_EXP + 1.0) * b);
        2.0 * D * BEKKER * (u(front) - u(rear))
    };
    let first_moment = |a: f64, b: f64| {
        let u = |s: f64| {
            let v = a + b * s;
            (v.powf(N_EXP + 2.0) / (N_EXP + 2.0) - a * v.powf(N_EXP + 1.0) / (N_EXP + 1.0)) / (b * b)
        };
        u(front) - u(rear)
    };
    let solve_h = |theta: f64| {
        let (mut lo, mut hi) = (1e-6, 0.1);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if force(mid, theta.sin()) > WEIGHT_IN_WATER_N { hi = mid } else { lo = mid }
        }
        0.5 * (lo + hi)
    };
    let moment = |theta: f64| {
        let h = solve_h(theta);
        let b = theta.sin();
        let zeroth = force(h, b) / (2.0 * D * BEKKER);
        theta.cos() * first_moment(h, b) - h2 * theta.sin() * zeroth
    };
    // Mass centre 0.1 m behind the patch middle: the rear sinks more, θ < 0 (nose up).
    let (mut lo, mut hi) = (-0.01, -1e-7);
    assert!(moment(lo) * moment(hi) < 0.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if moment(mid) * moment(lo) > 0.0 { lo = mid } else { hi = mid }
    }
    let theta = 0.5 * (lo + hi);
    (theta, solve_h(theta) + 0.5 * (rear + front) * theta.sin())
}

#[test]
fn pitch_trim_balances_the_weight_moment() {
    let (theta_ref, mean_sinkage_ref) = closed_form_pitch_trim();
    println!("closed-form trim: pitch {:.5} deg, mean sinkage {:.6} m", theta_ref.to_degrees(), mean_sinkage_ref);
    for (n, tolerance) in [(400, 0.01), (8, 0.02)] {
        let c = config_with_elements(n);
        let f = floor(&c);
        let mut miner = Miner::new(&c);
        run(&mut miner, &f, [0.0, 0.0], 20.0, c.solver.dt_s);
        let (_, pitch, _) = miner.state.orientation.euler_angles();
        let err = pitch / theta_ref - 1.0;
        println!("N = {n}: pitch {:.5} deg ({:+.3} % of closed form)", pitch.to_degrees(), 100.0 * err);
        assert!(pitch < 0.0, "rear-heavy miner must trim nose up (negative pitch): {pitch}");
        assert!(err.abs() < tolerance, "N = {n}: pitch error {err}");
        // The normal forces' moment about the mass centre vanishes: Σ x_i F_i = 0 with x_i the world
        // horizontal lever, relative to the weight's scale W·L1.
        let rotation = miner.state.orientation.to_rotation_matrix();
        let mut moment = 0.0;
        for (k, e) in miner.loads().elements.iter().enumerate() {
            let y = miner.params.track_y_m[k / n as usize];
            let lever = rotation * nalgebra::Vector3::new(e.s_m, y, miner.params.track_bottom_z_m);
            moment += lever.x * e.normal_n;
        }
        assert!(moment.abs() < 1e-6 * WEIGHT_IN_WATER_N * L1, "residual pitch moment {moment} N m");
        let sink_err = miner.loads().mean_sinkage_m / mean_sinkage_ref - 1.0;
        assert!(sink_err.abs() < 0.01, "N = {n}: mean sinkage error {sink_err}");
    }
}

/// MODEL.md §1: F = [A c + W tan φ + 2 L1 h c + (2/π) W tan φ (h/b) arccot(h/b)] · s̄(i), with
/// s̄ = (K_r/U)[U - (1 - e^-U) + a e ((1 - e^-U) - (1 - e^-2U)/2)], U = i L1/K_ω, a = 1/(K_r(1 - 1/e)) - 1.
fn closed_form_thrust(slip: f64, track_load_n: f64) -> f64 {
    let (c, tan_phi, h, k_r, k_w) = (4000.0, 5.0f64.to_radians().tan(), 0.13, 0.28, 0.035);
    let a = 1.0 / (k_r * (1.0 - 1.0 / E)) - 1.0;
    let u = slip * L1 / k_w;
    let s_bar = (k_r / u) * (u - (1.0 - (-u).exp()) + a * E * ((1.0 - (-u).exp()) - (1.0 - (-2.0 * u).exp()) / 2.0));
    let ratio = h / D;
    let grouser = 2.0 * L1 * h * c + (2.0 / PI) * track_load_n * tan_phi * ratio * (1.0 / ratio).atan();
    (D * L1 * c + track_load_n * tan_phi + grouser) * s_bar
}

fn discrete_thrust(miner: &mut Miner, f: &Seafloor, slip: f64, track_speed: f64) -> (f64, f64) {
    let c = paper_config();
    miner.place_at_rest(f, 0.0, 0.0, 0.0);
    let _ = c;
    miner.state.track_speed_m_s = [track_speed; 2];
    miner.state.velocity_m_s = nalgebra::Vector3::new((1.0 - slip) * track_speed, 0.0, 0.0);
    let loads = miner.evaluate(f);
    (loads.tracks[LEFT].thrust_n, loads.tracks[LEFT].load_n)
}

#[test]
fn thrust_against_slip_converges_to_closed_form() {
    let c = config_with_elements(400);
    let f = floor(&c);
    let mut miner = Miner::new(&c);
    let mut worst: f64 = 0.0;
    let mut peak = (0.0, 0.0);
    // 0.1 % to 50 % slip on a log grid.
    let slips: Vec<f64> = (0..=60).map(|k| 0.001 * (500.0f64).powf(k as f64 / 60.0)).collect();
    for &slip in &slips {
        let (thrust, load) = discrete_thrust(&mut miner, &f, slip, 0.5);
        let reference = closed_form_thrust(slip, load);
        let err = thrust / reference - 1.0;
        worst = worst.max(err.abs());
        if thrust > peak.1 {
            peak = (slip, thrust);
        }
    }
    println!("400 elements: worst thrust error {:.4} % over 0.1-50 % slip; discrete peak at {:.3} % slip", 100.0 * worst, 100.0 * peak.0);
    assert!(worst < 0.01, "thrust error {worst}");
    assert!(peak.0 > 0.006 && peak.0 < 0.010, "peak near 0.8 % slip: {}", peak.0);
    // s̄ at the peak is about 0.85 (MODEL.md).
    let (_, load) = discrete_thrust(&mut miner, &f, peak.0, 0.5);
    let base = closed_form_thrust(peak.0, load) / closed_form_thrust(1e6, load) * 0.28;
    assert!((base - 0.85).abs() < 0.02, "peak s̄ {base}");
}

#[test]
fn straight_run_settles_where_thrust_equals_resistance() {
    let c = paper_config();
    let f = floor(&c);
    let mut miner = Miner::new(&c);
    run(&mut miner, &f, [0.5, 0.5], 60.0, c.solver.dt_s);
    let loads = miner.loads().clone();
    let thrust = loads.tracks[LEFT].thrust_n + loads.tracks[RIGHT].thrust_n;
    assert!((miner.state.velocity_m_s.x - 0.5 * (1.0 - loads.tracks[LEFT].slip)).abs() < 1e-6);
    assert!((thrust / loads.resistance_total_n - 1.0).abs() < 1e-4, "thrust {thrust} vs resistance {}", loads.resistance_total_n);

    // Resistances by hand: drag ½·1.2·1025·(5.2·3)·u² (2398.5 N at 0.5 m/s); internal 0.05·W (kept in the
    // body's balance, as in the paper's (6): issue 11's decision, paper.toml);
    // compaction (11) 145.77 N per track at W/2 (terrain tests work it); bulldozing (12) on the 1.7 m
    // front at each leading element's sinkage (thrust below the mass centre trims the running miner
    // differently from the static one, so the sinkage is read from the run).
    let u = miner.state.velocity_m_s.x;
    let drag = 0.5 * 1.2 * 1025.0 * 15.6 * u * u;
    let n = miner.params.elements_per_track;
    let bulldozing: f64 = [n - 1, 2 * n - 1]
        .iter()
        .map(|&i| {
            let z = loads.elements[i].sinkage_m;
            1.7 * (0.67 * 4000.0 * z * 7.177_572 + 0.5 * z * z * 1716.75 * 12.562_497)
        })
        .sum();
    let hand = drag + 0.05 * WEIGHT_IN_WATER_N + 2.0 * 145.77 + bulldozing;
    let err = loads.resistance_total_n / hand - 1.0;
    println!("resistance {:.1} N vs hand {hand:.1} N ({:+.3} %)", loads.resistance_total_n, 100.0 * err);
    assert!(err.abs() < 0.001, "resistance error {err}");

    // The slip at which the closed-form thrust of two tracks equals that resistance.
    let target = loads.resistance_total_n;
    let w = 0.5 * WEIGHT_IN_WATER_N;
    let (mut lo, mut hi) = (1e-7, 0.008);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if 2.0 * closed_form_thrust(mid, w) > target { hi = mid } else { lo = mid }
    }
    let slip_ref = 0.5 * (lo + hi);
    let slip = 0.5 * (loads.tracks[LEFT].slip + loads.tracks[RIGHT].slip);
    let err = slip / slip_ref - 1.0;
    println!("steady slip {:.6} vs closed form {slip_ref:.6} ({:+.2} %)", slip, 100.0 * err);
    assert!(err.abs() < 0.03, "slip error {err}");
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
        let command = if t < 20.0 { [0.5, 0.5] } else if t < 40.0 { [0.0, 0.0] } else { [-0.3, -0.3] };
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

/// Newton's stopping tolerance on the velocities (miner.rs, 1e-5 m/s): a speed is only known to this.
const VELOCITY_RESOLUTION_M_S: f64 = 1e-5;

/// How a run starts: at rest, or cruising straight at the commands' mean with the belts at their commands.
#[derive(Clone, Copy, Debug)]
enum Start {
    Rest,
    Cruise,
}

/// Steps the miner on flat ground with fixed commands and calls `each` with its forward ground speed and
/// the loads after every step.
fn drive(c: &SystemConfig, command: [f64; 2], start: Start, seconds: f64, mut each: impl FnMut(f64, &deepsea_core::miner::MinerLoads)) {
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

/// Issue 11: on a weak sediment the belts spin past the shear peak; the internal resistance then acted
/// with the belt's sign and drove the miner backwards (to -0.19 m/s at slip 1.48). A resistance can only
/// take energy out of the body's motion, so over a grid of sediments and commands (both belts the same
/// way), from rest and from cruise, the ground speed never opposes both commands, and the resistances'
/// summed power on the body is never positive.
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

/// The case: 300 Pa cohesion, both belts at 0.4 m/s. Past the shear peak the thrust falls to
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
