//! The hose force on the miner against a converged small-step explicit run of the same model, driven by
//! the same commands over a mode II turn.

use deepsea_core::physics::CoupledSystem;
use deepsea_core::system::Episode;
use deepsea_core::physics::CurrentProfile;
use deepsea_core::system::MiningPath;
use deepsea_core::physics::Integrator;
use deepsea_core::test_support::{configs_dir, paper_config};

/// The system at the moment the miner is `before_turn_m` short of mode II's first turn under the baseline
/// controller, and the baseline's commands (one per 0.1 s pipeline step) over the next `duration_s`.
fn mode_ii_turn(before_turn_m: f64, duration_s: f64) -> (CoupledSystem, Vec<[f64; 4]>, Vec<[f64; 3]>) {
    let path = MiningPath::from_file(&configs_dir().join("paths").join("mode_II.toml")).unwrap();
    let turn_m = path.first_turn_start_m();
    let mut e = Episode::new(&paper_config(), path, CurrentProfile::still()).unwrap();
    while e.at.s_m < turn_m - before_turn_m {
        let c = e.baseline_command();
        e.step(c).unwrap();
    }
    let start = e.system.clone();
    let steps = (duration_s / e.system.dt_s()).round() as usize;
    let mut commands = Vec::with_capacity(steps);
    let mut forces = Vec::with_capacity(steps);
    for _ in 0..steps {
        let c = e.baseline_command();
        e.step(c).unwrap();
        commands.push(c);
        forces.push(e.system.hose_force_body_n().into());
    }
    (start, commands, forces)
}

/// The hose force on the miner (body frame) at the end of each 0.1 s command interval, the system stepped
/// with `pipe_dt_s` and `integrator` (the miner's step at most 0.01 s).
fn replay(start: &CoupledSystem, commands: &[[f64; 4]], pipe_dt_s: f64, integrator: Option<Integrator>) -> Vec<[f64; 3]> {
    let mut s = start.clone();
    let interval = s.dt_s();
    if let Some(integrator) = integrator {
        s.set_stepping(pipe_dt_s, 0.01, integrator);
    }
    let per_command = (interval / pipe_dt_s).round() as usize;
    commands
        .iter()
        .map(|c| {
            for _ in 0..per_command {
                s.step([c[0], c[1]], [c[2], c[3]]).unwrap();
            }
            s.hose_force_body_n().into()
        })
        .collect()
}

/// The coupling's handoff alone: the miner moves through each 0.1 s under the force from its start (as
/// the default coupling does), the chain follows explicitly in 1 ms steps with its end moved linearly.
fn replay_lagged(start: &CoupledSystem, commands: &[[f64; 4]]) -> Vec<[f64; 3]> {
    use deepsea_core::physics::PointLoad;
    let mut s = start.clone();
    let arm = s.attachment_body_m;
    commands
        .iter()
        .map(|c| {
            let (p0, _) = s.attachment_world();
            for _ in 0..10 {
                s.miner.step(&s.floor, [c[0], c[1]], 0.01).unwrap();
            }
            let (p1, _) = s.attachment_world();
            let v = (p1 - p0) / 0.1;
            for k in 1..=100 {
                let t = s.chain.time_s + 1e-3;
                s.ship.advance([c[2], c[3]], 1e-3);
                let (top, tv) = s.ship.hang_off(t);
                s.chain.top.point_m = top;
                s.chain.top.velocity_m_s = tv;
                let b = s.chain.bottom.as_mut().unwrap();
                b.point_m = p0 + (p1 - p0) * (k as f64 / 100.0);
                b.velocity_m_s = v;
                s.chain.step(1e-3, Integrator::Explicit).unwrap();
            }
            let f = s.chain.joint_forces().bottom_on_anchor_n;
            s.miner.external = Some(PointLoad { force_world_n: f, point_body_m: arm });
            (s.miner.state.orientation.inverse() * f).into()
        })
        .collect()
}

fn rms_difference(a: &[[f64; 3]], b: &[[f64; 3]], k: usize) -> f64 {
    (a.iter().zip(b).map(|(x, y)| (x[k] - y[k]).powi(2)).sum::<f64>() / a.len() as f64).sqrt()
}

/// Over mode II's first U-turn (200 s from 10 m before it: the baseline's relay turns excite the lower
/// buoyancy module's 4.7 rad/s bobbing on the hose's stretch by up to +-2.5 kN), the 0.1 s samples of the
/// default step's hose force on the miner stay within 2 % (rms, of the mean vertical force) of a
/// converged 1 ms explicit run driven by the same commands from the same state. The reference's own
/// uncertainty, its difference from a 0.5 ms run over the turn's most excited 30 s, is checked to be
/// below 0.1 % (it is about 0.01 %), so the tolerance is the 2 % criterion itself. Backward Euler
/// (θ = 1, the step before this test) is checked to fail it: the test tells the numerical damping of that
/// mode from the physics. The whole turn, not a shorter segment: the error is not uniform along it (the
/// most excited 30 s, 40 m into the turn, alone give 2.7 %, backward Euler 5.1 %), and the 1 ms
/// reference of 200 s costs only a few seconds.
#[test]
fn hose_force_on_the_miner_matches_a_converged_small_step_run_over_a_turn() {
    let (start, commands, ours) = mode_ii_turn(10.0, 200.0);
    let fine = replay(&start, &commands, 1e-3, Some(Integrator::Explicit));
    // The halving check on the turn's most excited 30 s (160-190 s in).
    let (window, length) = (1600, 300);
    let mut window_start = start.clone();
    for c in &commands[..window] {
        window_start.step([c[0], c[1]], [c[2], c[3]]).unwrap();
    }
    let window_fine = replay(&window_start, &commands[window..window + length], 1e-3, Some(Integrator::Explicit));
    let window_finer = replay(&window_start, &commands[window..window + length], 5e-4, Some(Integrator::Explicit));
    let backward_euler = replay(&start, &commands, 0.1, Some(Integrator::LinearlyImplicit { refresh_s: 5.0, theta: 1.0 }));
    // Its magnitude: a sign would turn every "within" below into a pass.
    let mean_vertical_n = (fine.iter().map(|f| f[2]).sum::<f64>() / fine.len() as f64).abs();
    let percent = |a: &[[f64; 3]], k: usize| 100.0 * rms_difference(a, &fine, k) / mean_vertical_n;
    let uncertainty = (0..3).map(|k| 100.0 * rms_difference(&window_finer, &window_fine, k) / mean_vertical_n).fold(0.0, f64::max);
    println!(
        "mean vertical {mean_vertical_n:.0} N; rms difference, % of it (long, lat, vert): default {:.2} {:.2} {:.2}, backward Euler {:.2} {:.2} {:.2}; reference halving {uncertainty:.3}",
        percent(&ours, 0), percent(&ours, 1), percent(&ours, 2), percent(&backward_euler, 0), percent(&backward_euler, 1), percent(&backward_euler, 2)
    );
    assert!(uncertainty < 0.1, "the reference is not converged: {uncertainty} %");
    for k in 0..3 {
        assert!(percent(&ours, k) <= 2.0, "component {k}: {} % of the mean vertical force", percent(&ours, k));
    }
    assert!(percent(&backward_euler, 2) > 2.0, "backward Euler no longer rings off the reference: {}", percent(&backward_euler, 2));
}

/// Writes the series for the report's plot and prints the rms differences (run by hand).
#[test]
#[ignore]
fn experiment_write_series() {
    let duration: f64 = std::env::var("RINGING_DURATION_S").ok().and_then(|v| v.parse().ok()).unwrap_or(200.0);
    let (start, commands, closed) = mode_ii_turn(10.0, duration);
    let ours = replay(&start, &commands, 0.1, None);
    assert_eq!(ours, closed, "the replay is the closed-loop run");
    let mut series: Vec<(String, Vec<[f64; 3]>)> = vec![("ours".into(), ours.clone())];
    if std::env::var("RINGING_SPLIT").is_ok() {
        series.push(("lagged_explicit_1ms".into(), replay_lagged(&start, &commands)));
        for h in [0.05, 0.02, 0.01] {
            series.push((format!("implicit_{}ms", h * 1e3), replay(&start, &commands, h, Some(Integrator::LinearlyImplicit { refresh_s: 5.0, theta: 1.0 }))));
        }
    }
    let thetas = std::env::var("RINGING_THETAS").unwrap_or_default();
    for theta in thetas.split(',').filter_map(|v| v.parse::<f64>().ok()) {
        series.push((format!("theta_{theta}"), replay(&start, &commands, 0.1, Some(Integrator::LinearlyImplicit { refresh_s: 5.0, theta }))));
    }
    for h in [1e-3, 5e-4] {
        let t = std::time::Instant::now();
        let r = replay(&start, &commands, h, Some(Integrator::Explicit));
        eprintln!("explicit {h} s: {:.1} s wall", t.elapsed().as_secs_f64());
        series.push((format!("explicit_{}ms", h * 1e3), r));
    }
    let reference = &series.last().unwrap().1;
    let mean_vert = reference.iter().map(|f| f[2]).sum::<f64>() / reference.len() as f64;
    for (name, s) in &series {
        let d: Vec<f64> = (0..3).map(|k| rms_difference(s, reference, k)).collect();
        eprintln!("{name}: rms diff long {:.1} lat {:.1} vert {:.1} N = {:.2} % of mean vert {:.0} N", d[0], d[1], d[2], 100.0 * d[2] / mean_vert, mean_vert);
    }
    let out = std::env::var("RINGING_OUT").unwrap_or_else(|_| "/tmp/ringing_series.csv".into());
    let mut text = String::from("t_s");
    for (name, _) in &series {
        for c in ["long", "lat", "vert"] {
            text += &format!(",{name}_{c}_n");
        }
    }
    text += "\n";
    for i in 0..commands.len() {
        text += &format!("{}", start.time_s + 0.1 * (i + 1) as f64);
        for (_, s) in &series {
            for k in 0..3 {
                text += &format!(",{}", s[i][k]);
            }
        }
        text += "\n";
    }
    std::fs::write(&out, text).unwrap();
}

/// The reference's force at every 1 ms step and the commands, to see what the 0.1 s samples miss.
#[test]
#[ignore]
fn experiment_fine_reference() {
    let before: f64 = std::env::var("RINGING_BEFORE_M").ok().and_then(|v| v.parse().ok()).unwrap_or(10.0);
    let duration: f64 = std::env::var("RINGING_DURATION_S").ok().and_then(|v| v.parse().ok()).unwrap_or(40.0);
    let (start, commands, closed) = mode_ii_turn(before, duration);
    let mut s = start.clone();
    s.set_stepping(1e-3, 0.01, Integrator::Explicit);
    let mut text = String::from("t_s,left_m_s,right_m_s,ship_vx_m_s,ship_vy_m_s,long_n,lat_n,vert_n,ours_vert_n,pitch_deg,yaw_rate_deg_s,att_vz_m_s\n");
    for (i, c) in commands.iter().enumerate() {
        for k in 0..100 {
            s.step([c[0], c[1]], [c[2], c[3]]).unwrap();
            let f = s.hose_force_body_n();
            let (_, pitch, _) = s.miner.state.orientation.euler_angles();
            let (_, v) = s.attachment_world();
            let ours = if k == 99 { closed[i][2] } else { f64::NAN };
            text += &format!(
                "{},{},{},{},{},{},{},{},{},{},{},{}\n",
                s.time_s, c[0], c[1], c[2], c[3], f.x, f.y, f.z, ours, pitch.to_degrees(),
                s.miner.state.angular_velocity_rad_s.z.to_degrees(), v.z
            );
        }
    }
    std::fs::write("/tmp/ringing_fine.csv", text).unwrap();
}

/// The force at every step of an episode's first seconds (run by hand).
#[test]
#[ignore]
fn experiment_start() {
    let path = MiningPath::from_file(&configs_dir().join("paths").join("mode_I.toml")).unwrap();
    let mut e = Episode::new(&paper_config(), path, CurrentProfile::still()).unwrap();
    let start = e.system.clone();
    let mut commands = Vec::new();
    let mut ours = Vec::new();
    for _ in 0..40 {
        let c = e.baseline_command();
        e.step(c).unwrap();
        commands.push(c);
        ours.push(e.system.hose_force_body_n());
    }
    let reference = replay(&start, &commands, 1e-3, Some(Integrator::Explicit));
    for (i, (o, r)) in ours.iter().zip(&reference).enumerate() {
        println!("{:.1} {:.0} {:.0} | {:.0} {:.0}", 0.1 * (i + 1) as f64, o.x, o.z, r[0], r[2]);
    }
}
