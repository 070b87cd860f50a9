//! The hose force on the miner against a converged small-step explicit run of the same model, driven by
//! the same commands over a mode II turn.

#[path = "support/ringing.rs"]
#[allow(dead_code)] // the studies' helpers too (examples/hose_force_studies.rs)
mod ringing;

use deepsea_core::physics::Integrator;
use ringing::{mode_ii_turn, replay, rms_difference};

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
    let backward_euler =
        replay(&start, &commands, 0.1, Some(Integrator::LinearlyImplicit { refresh_s: 5.0, theta: 1.0 }));
    // Its magnitude: a sign would turn every "within" below into a pass.
    let mean_vertical_n = (fine.iter().map(|f| f[2]).sum::<f64>() / fine.len() as f64).abs();
    let percent = |a: &[[f64; 3]], k: usize| 100.0 * rms_difference(a, &fine, k) / mean_vertical_n;
    let uncertainty =
        (0..3).map(|k| 100.0 * rms_difference(&window_finer, &window_fine, k) / mean_vertical_n).fold(0.0, f64::max);
    println!(
        "mean vertical {mean_vertical_n:.0} N; rms difference, % of it (long, lat, vert): default {:.2} {:.2} {:.2}, backward Euler {:.2} {:.2} {:.2}; reference halving {uncertainty:.3}",
        percent(&ours, 0), percent(&ours, 1), percent(&ours, 2), percent(&backward_euler, 0), percent(&backward_euler, 1), percent(&backward_euler, 2)
    );
    assert!(uncertainty < 0.1, "the reference is not converged: {uncertainty} %");
    for k in 0..3 {
        assert!(percent(&ours, k) <= 2.0, "component {k}: {} % of the mean vertical force", percent(&ours, k));
    }
    assert!(
        percent(&backward_euler, 2) > 2.0,
        "backward Euler no longer rings off the reference: {}",
        percent(&backward_euler, 2)
    );
}
