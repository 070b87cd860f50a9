//! The default linearly-implicit step against a converged explicit small-step run of the same model on
//! a heave-plus-tow case (issue 3 item 6): top tension amplitude within 2 %, buffer position within
//! 0.1 m, lift-pipe deflection within 0.05°. (Met at the default 0.02 s step; the issue asks for at
//! least 0.05 s, where this case is not stable yet.)

use deepsea_core::ocean::CurrentProfile;
use deepsea_core::pipe::*;
use deepsea_core::ship::Ship;
use nalgebra::Vector3;

const SAMPLE_S: f64 = 0.1;
const HEAVE_PERIOD_S: f64 = 8.0;

struct Sample {
    t: f64,
    tension: f64,
    buffer: Vector3<f64>,
    deflection_deg: f64,
}

fn heave_and_tow(dt: f64, integrator: Integrator, seconds: f64) -> Vec<Sample> {
    let config = deepsea_core::test_support::paper_config();
    let (mut chain, layout) = build_pipeline(&config, Vector3::zeros(), CurrentProfile::still(), false);
    prestretch_hanging(&mut chain, layout.buffer_index + 1, 0.0);
    chain.solve_static(30).unwrap();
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
            chain.step(dt, integrator).unwrap();
        }
        // Measure with the hang-off where it is now.
        let (p, v) = ship.hang_off(t);
        chain.top.point_m = p;
        chain.top.velocity_m_s = v;
        let chord = chain.bottom_point(layout.buffer_index - 1) - chain.top_point(0);
        out.push(Sample {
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
    let default = heave_and_tow(
        config.solver.pipe_dt_s,
        Integrator::LinearlyImplicit { refresh_s: config.solver.pipe_jacobian_refresh_s },
        seconds,
    );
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
    let deflection_err = default.iter().zip(&reference).map(|(a, b)| (a.deflection_deg - b.deflection_deg).abs()).fold(0.0, f64::max);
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


