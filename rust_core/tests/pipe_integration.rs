//! The default linearly-implicit step against a converged explicit small-step run of the same model on
//! a heave-plus-tow case, at the configured step (`solver.pipe_dt_s`): top tension amplitude within 2 %,
//! buffer position within 0.1 m, lift-pipe deflection within 0.05°.

use deepsea_core::physics::CurrentProfile;
use deepsea_core::physics::Ship;
use deepsea_core::physics::*;
use nalgebra::Vector3;

const SAMPLE_S: f64 = 0.1;
const HEAVE_PERIOD_S: f64 = 8.0;

struct Sample {
    hose_end_force: Vector3<f64>,
    t: f64,
    tension: f64,
    buffer: Vector3<f64>,
    deflection_deg: f64,
}

fn heave_and_tow(dt: f64, integrator: Integrator, seconds: f64) -> Vec<Sample> {
    heave_and_tow_system(dt, integrator, seconds, false)
}

/// With `hose`, the hose's end starts 3 m above the seafloor 50 m ahead and moves with the tow.
fn heave_and_tow_system(dt: f64, integrator: Integrator, seconds: f64, hose: bool) -> Vec<Sample> {
    let config = deepsea_core::test_support::paper_config();
    let anchor = Vector3::new(50.0, 0.0, -config.water.depth_m + 3.0);
    let (mut chain, layout) =
        static_pipeline(&config, Vector3::zeros(), CurrentProfile::still(), hose.then_some(anchor)).unwrap();
    let mut ship = Ship::new(&config.ship, 0.0, 0.0);
    let steps_per_sample = (SAMPLE_S / dt).round() as usize;
    let samples = (seconds / SAMPLE_S).round() as usize;
    let mut out = Vec::new();
    let mut t = 0.0;
    for _ in 0..samples {
        for _ in 0..steps_per_sample {
            ship.advance([0.4, 0.0], dt);
            t += dt;
            let (p, v) = ship.hang_off(t);
            chain.top.point_m = p;
            chain.top.velocity_m_s = v;
            if let Some(b) = chain.bottom.as_mut() {
                // The end moves with the ship once the ship's DP has it going (from 5 s, at 0.3 m/s).
                let x = 0.3 * (t - 5.0).max(0.0);
                b.point_m = anchor + Vector3::new(x, 0.0, 0.0);
                b.velocity_m_s = Vector3::new(if t > 5.0 { 0.3 } else { 0.0 }, 0.0, 0.0);
            }
            chain.step(dt, integrator).unwrap();
        }
        // Measure with the hang-off where it is now.
        let (p, v) = ship.hang_off(t);
        chain.top.point_m = p;
        chain.top.velocity_m_s = v;
        let chord = chain.bottom_point(layout.buffer_index - 1) - chain.top_point(0);
        out.push(Sample {
            hose_end_force: chain.joint_forces().bottom_on_anchor_n,
            t,
            tension: chain.joint_forces().top_on_ship_n.norm(),
            buffer: chain.state.position_m[layout.buffer_index],
            deflection_deg: (chord.x.hypot(chord.y) / -chord.z).atan().to_degrees(),
        });
    }
    out
}

/// Amplitude of the top tension at the heave frequency over the last two heave periods: least squares
/// of c + d t + a sin ωt + b cos ωt. The sampled extremes would instead pick up whatever axial ringing
/// (tens of rad/s, lightly damped) happens to be in phase at the sample instants.
fn amplitude(samples: &[Sample]) -> f64 {
    let w = std::f64::consts::TAU / HEAVE_PERIOD_S;
    let count = (2.0 * HEAVE_PERIOD_S / SAMPLE_S).round() as usize;
    let tail = &samples[samples.len() - count..];
    let mut normal = nalgebra::Matrix4::<f64>::zeros();
    let mut rhs = nalgebra::Vector4::<f64>::zeros();
    for s in tail {
        let basis = nalgebra::Vector4::new(1.0, s.t, (w * s.t).sin(), (w * s.t).cos());
        normal += basis * basis.transpose();
        rhs += basis * s.tension;
    }
    let coef = normal.lu().solve(&rhs).expect("well posed");
    coef[2].hypot(coef[3])
}

#[test]
fn default_step_matches_converged_explicit_run_on_heave_and_tow() {
    let config = deepsea_core::test_support::paper_config();
    let seconds = 32.0;
    let default = heave_and_tow(config.solver.pipe_dt_s, Integrator::from_solver(&config.solver), seconds);
    let reference = heave_and_tow(2.5e-4, Integrator::Explicit, seconds);
    let finer = heave_and_tow(1.25e-4, Integrator::Explicit, seconds);
    // The reference is converged: halving its step changes nothing visible.
    let ref_amp = amplitude(&reference);
    let halving = amplitude(&finer) / ref_amp - 1.0;
    let halving_buffer = finer.iter().zip(&reference).map(|(a, b)| (a.buffer - b.buffer).norm()).fold(0.0, f64::max);
    println!("explicit 0.125 ms vs 0.25 ms: amplitude {:.1} vs {:.1} N ({:+.4} %), buffer {halving_buffer:.5} m; default {:.1} N", amplitude(&finer), ref_amp, 100.0 * halving, amplitude(&default));
    assert!(halving.abs() < 1e-3 && halving_buffer < 1e-3, "the reference is not converged");
    let amp_err = amplitude(&default) / ref_amp - 1.0;
    let buffer_err = default.iter().zip(&reference).map(|(a, b)| (a.buffer - b.buffer).norm()).fold(0.0, f64::max);
    let deflection_err =
        default.iter().zip(&reference).map(|(a, b)| (a.deflection_deg - b.deflection_deg).abs()).fold(0.0, f64::max);
    let max_deflection = reference.iter().map(|s| s.deflection_deg).fold(0.0, f64::max);
    println!(
        "heave + tow, dt {} s vs explicit 0.25 ms: top tension amplitude {:.0} N vs {:.0} N ({:+.3} %), buffer within {:.4} m, deflection within {:.4} deg (max {:.3} deg)",
        config.solver.pipe_dt_s,
        amplitude(&default),
        ref_amp,
        100.0 * amp_err,
        buffer_err,
        deflection_err,
        max_deflection
    );
    assert!(amp_err.abs() < 0.02, "{amp_err}");
    assert!(deflection_err < 0.05, "{deflection_err}");
    assert!(buffer_err < 0.1, "{buffer_err}");
}

#[test]
fn full_system_with_hose_matches_converged_explicit_run() {
    let config = deepsea_core::test_support::paper_config();
    let seconds = 24.0;
    let implicit = Integrator::from_solver(&config.solver);
    let default = heave_and_tow_system(config.solver.pipe_dt_s, implicit, seconds, true);
    let reference = heave_and_tow_system(2.5e-4, Integrator::Explicit, seconds, true);
    let finer = heave_and_tow_system(1.25e-4, Integrator::Explicit, seconds, true);
    let worst = |a: &[Sample], b: &[Sample], f: &dyn Fn(&Sample) -> f64| {
        a.iter().zip(b).map(|(x, y)| (f(x) - f(y)).abs()).fold(0.0, f64::max)
    };
    let buffer =
        |a: &[Sample], b: &[Sample]| a.iter().zip(b).map(|(x, y)| (x.buffer - y.buffer).norm()).fold(0.0, f64::max);
    // The end force rings at the joint spring's own frequency (hundreds of rad/s), so sampled values
    // differ run to run; its mean over the last two heave periods is what the comparison is about.
    let mean_force = |a: &[Sample]| {
        let tail = &a[a.len() - 160..];
        tail.iter().map(|s| s.hose_end_force).sum::<Vector3<f64>>() / tail.len() as f64
    };
    let end_force = |a: &[Sample], b: &[Sample]| (mean_force(a) - mean_force(b)).norm();
    println!(
        "explicit halving: buffer {:.5} m, end force {:.1} N",
        buffer(&finer, &reference),
        end_force(&finer, &reference)
    );
    assert!(buffer(&finer, &reference) < 1e-3 && end_force(&finer, &reference) < 50.0, "the reference is converged");
    let amp_err = amplitude(&default) / amplitude(&reference) - 1.0;
    let buffer_err = buffer(&default, &reference);
    let deflection_err = worst(&default, &reference, &|s| s.deflection_deg);
    let force_err = end_force(&default, &reference);
    let force_scale = mean_force(&reference).norm();
    println!(
        "full system with hose, dt {} s vs explicit 0.25 ms: tension amplitude {:+.3} %, buffer within {buffer_err:.4} m, deflection within {deflection_err:.4} deg, mean hose end force within {force_err:.0} N of {force_scale:.0} N",
        config.solver.pipe_dt_s,
        100.0 * amp_err
    );
    assert!(amp_err.abs() < 0.02, "{amp_err}");
    assert!(buffer_err < 0.1, "{buffer_err}");
    assert!(deflection_err < 0.05, "{deflection_err}");
    assert!(force_err < 0.02 * force_scale, "{force_err}");
}
