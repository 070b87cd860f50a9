//! Studies of the hose force over a mode II turn (the series for the report's plot, a finer reference,
//! an episode's first seconds). Run one with
//! `cargo run --release -p deepsea_core --example hose_force_studies -- <study>` (no argument lists them);
//! their settings come from the environment variables each names (RINGING_*).

#[path = "../tests/support/ringing.rs"]
mod ringing;

use deepsea_core::physics::{CurrentProfile, Integrator};
use deepsea_core::system::{Episode, MiningPath};
use deepsea_core::test_support::{configs_dir, paper_config};
use ringing::*;

/// Writes the series for the report's plot and prints the rms differences (run by hand).
fn experiment_write_series() {
    let duration: f64 = std::env::var("RINGING_DURATION_S").ok().and_then(|v| v.parse().ok()).unwrap_or(200.0);
    let (start, commands, closed) = mode_ii_turn(10.0, duration);
    let ours = replay(&start, &commands, 0.1, None);
    assert_eq!(ours, closed, "the replay is the closed-loop run");
    let mut series: Vec<(String, Vec<[f64; 3]>)> = vec![("ours".into(), ours.clone())];
    if std::env::var("RINGING_SPLIT").is_ok() {
        series.push(("lagged_explicit_1ms".into(), replay_lagged(&start, &commands)));
        for h in [0.05, 0.02, 0.01] {
            series.push((
                format!("implicit_{}ms", h * 1e3),
                replay(&start, &commands, h, Some(Integrator::LinearlyImplicit { refresh_s: 5.0, theta: 1.0 })),
            ));
        }
    }
    let thetas = std::env::var("RINGING_THETAS").unwrap_or_default();
    for theta in thetas.split(',').filter_map(|v| v.parse::<f64>().ok()) {
        series.push((
            format!("theta_{theta}"),
            replay(&start, &commands, 0.1, Some(Integrator::LinearlyImplicit { refresh_s: 5.0, theta })),
        ));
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
        eprintln!(
            "{name}: rms diff long {:.1} lat {:.1} vert {:.1} N = {:.2} % of mean vert {:.0} N",
            d[0],
            d[1],
            d[2],
            100.0 * d[2] / mean_vert,
            mean_vert
        );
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
                s.time_s,
                c[0],
                c[1],
                c[2],
                c[3],
                f.x,
                f.y,
                f.z,
                ours,
                pitch.to_degrees(),
                s.miner.state.angular_velocity_rad_s.z.to_degrees(),
                v.z
            );
        }
    }
    std::fs::write("/tmp/ringing_fine.csv", text).unwrap();
}

/// The force at every step of an episode's first seconds (run by hand).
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

const STUDIES: &[(&str, fn())] = &[
    ("write_series", experiment_write_series),
    ("fine_reference", experiment_fine_reference),
    ("start", experiment_start),
];

fn main() {
    deepsea_core::test_support::run_study("hose_force_studies", STUDIES);
}
