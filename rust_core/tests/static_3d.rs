//! The static pipeline in three dimensions: the start in a cross and a turning current, with its
//! references (rotational symmetry, dynamic relaxation). Why the 3D start needs its pseudo-transient
//! solve is worked out by the studies of `examples/static_3d_studies.rs`.

use deepsea_core::physics::*;
use deepsea_core::physics::{CurrentPoint, CurrentProfile};
use deepsea_core::test_support::{cross_current, default_hose_anchor as default_anchor};
use nalgebra::Vector3;

/// The target: the default pipeline starts (its static shape converges) in a 90 deg cross
/// current and in a current that turns by 90 deg with depth (surface along the plane, seafloor across).
#[test]
fn cross_and_turning_currents_start() {
    let config = deepsea_core::test_support::paper_config();
    let anchor = default_anchor(&config);
    for (label, current) in [("cross", cross_current(0.2)), ("turning", turning_current(&config))] {
        let outcome = static_pipeline(&config, Vector3::zeros(), current, Some(anchor));
        assert!(outcome.is_ok(), "{label}: {:?}", outcome.err());
    }
}

/// The two starts of `deepsea bench static`'s 3,000 draws (seeds 0-2) that once found no step lowering
/// the 3D solve's merit, the miner within 30 m of the ship: they start, by the solve's continuation in the
/// current (without it both fail: their inputs as the bench drew them, to the last digit).
#[test]
fn the_bench_s_hard_starts_near_the_ship_converge() {
    let config = deepsea_core::test_support::paper_config();
    // (surface and seafloor speed m/s, surface direction and turn with depth deg, ship to miner m, bearing deg,
    // yaw deg): seed 1's draw 389 and seed 2's draw 760.
    let draws: [(f64, f64, f64, f64, f64, f64, f64); 2] = [
        (
            0.3772087450116879,
            0.045933364546836455,
            107.93725488612198,
            -76.96336756249924,
            26.756929558930764,
            189.32040887604646,
            194.15473910576324,
        ),
        (
            0.030013596169540024,
            0.07240247426684983,
            195.82687264437317,
            33.88944684273369,
            23.170218793933746,
            120.06930101129504,
            181.35884000219608,
        ),
    ];
    for (surface, bottom, direction, turn, distance, bearing, yaw) in draws {
        let current = CurrentProfile::linear_in_depth(surface, bottom, direction, turn, config.water.depth_m);
        let b = bearing.to_radians();
        let system =
            CoupledSystem::new(&config, [distance * b.cos(), distance * b.sin()], yaw.to_radians(), [0.0; 2], current);
        assert!(system.is_ok(), "{distance} m at {bearing} deg: {:?}", system.err());
    }
}

fn turning_current(config: &deepsea_core::config::SystemConfig) -> CurrentProfile {
    CurrentProfile::new(&[
        CurrentPoint { depth_m: 0.0, speed_m_s: 0.3, direction_deg: 0.0 },
        CurrentPoint { depth_m: config.water.depth_m, speed_m_s: 0.05, direction_deg: 90.0 },
    ])
}

/// Rotational symmetry: the whole problem (hose end and current) turned about the vertical through
/// the ship gives the shape turned, body for body. The in-plane start is the same by construction
/// (it is solved in the ship-miner plane's own frame); the 3D solve from it is not, as it runs in world
/// coordinates on the turned numbers. Both solves stop when the Newton correction is below
/// 1e-9 x (1 + total length) ~ 2e-6 m, so the shapes may differ by a few times that (more only along
/// soft directions, where the correction under-reads the error); 1e-4 m leaves a factor ~50 for that.
#[test]
fn cross_current_shape_turns_with_the_problem() {
    let config = deepsea_core::test_support::paper_config();
    let depth = config.water.depth_m;
    let (base, _) =
        static_pipeline(&config, Vector3::zeros(), cross_current(0.2), Some(Vector3::new(50.0, 0.0, -depth + 3.0)))
            .unwrap();
    for angle_deg in [37.0f64, 200.0] {
        let a = angle_deg.to_radians();
        let turn = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), a);
        let current =
            CurrentProfile::new(&[CurrentPoint { depth_m: 0.0, speed_m_s: 0.2, direction_deg: 90.0 + angle_deg }]);
        let (turned, _) =
            static_pipeline(&config, Vector3::zeros(), current, Some(turn * Vector3::new(50.0, 0.0, -depth + 3.0)))
                .unwrap();
        let worst = base
            .state
            .position_m
            .iter()
            .zip(&turned.state.position_m)
            .map(|(p, q)| (turn * p - q).norm())
            .fold(0.0, f64::max);
        assert!(worst < 1e-4, "turned by {angle_deg} deg: largest body position difference {worst:.3e} m");
    }
}

/// An env's resets on new lane patterns in still water solve one in-plane problem, turned and moved: the
/// shape kept from the first serves the others with the bits that solving each afresh gives (that the
/// shape itself turns with the problem is the test above).
#[test]
fn a_kept_in_plane_shape_has_the_bits_of_a_fresh_solve() {
    let config = deepsea_core::test_support::paper_config();
    let depth = config.water.depth_m;
    let mut starts = StaticStarts::default();
    for (angle_deg, ship_x_m, ship_y_m) in [(0.0f64, 0.0, 0.0), (37.0, 120.5, -3.25), (200.0, -40.0, 77.0)] {
        let turn = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), angle_deg.to_radians());
        let ship = Vector3::new(ship_x_m, ship_y_m, 0.0);
        let end = ship + turn * Vector3::new(50.0, 0.0, -depth + 3.0);
        let (kept, _) =
            static_pipeline_reusing(&config, ship, CurrentProfile::still(), Some(end), &mut starts).unwrap();
        let (fresh, _) = static_pipeline(&config, ship, CurrentProfile::still(), Some(end)).unwrap();
        assert_eq!(kept.state.position_m, fresh.state.position_m, "turned by {angle_deg} deg");
        assert_eq!(kept.state.orientation, fresh.state.orientation, "turned by {angle_deg} deg");
        assert_eq!(kept.top.point_m, ship);
        assert_eq!(kept.bottom.as_ref().map(|b| b.point_m), Some(end));
        // Turned and moved, it is still at rest: the dynamic model started from it stays put. The in-plane
        // saddle's growth (0.12 1/s) only triples a rounding error in 10 s, so 1 mm is far above what an
        // equilibrium leaves and far below what a misplaced end does (1 cm of end gives 1 cm).
        let start = kept.state.position_m.clone();
        let mut moving = kept;
        let integrator = Integrator::from_solver(&config.solver);
        for _ in 0..100 {
            moving.step(config.solver.pipe_dt_s, integrator).unwrap();
        }
        let drift_m = start.iter().zip(&moving.state.position_m).map(|(a, b)| (a - b).norm()).fold(0.0, f64::max);
        assert!(drift_m < 1e-3, "turned by {angle_deg} deg: a body moved {drift_m:.2e} m in 10 s");
    }
    assert_eq!(starts.len(), 1, "the three starts are one in-plane problem");
}

/// Dynamic-relaxation reference: the static shape in a cross current and in a turning one, every hose
/// body pushed 0.5 m further across (a smooth bump along the hose, so no joint opens), run by the
/// dynamic model in the same current with extra damping (velocities relaxed at 0.05 1/s each step,
/// which changes no equilibrium) until it stops, must come back to the static shape. Seafloor contact
/// is off in both, as in the static solve. Tolerances: 0.05 m in position, 0.5 % in top
/// tension and hose force on the miner. The run stops when no body moves more than 1e-4 m in 10 s;
/// the slowest mode decays at ~0.005 1/s then (turning current; 0.3 1/s of damping overdamped it to
/// 0.0015 1/s), so what is left is ~1e-4 m / (0.005 1/s x 10 s) ~ 2e-3 m, well inside 0.05 m.
#[test]
fn dynamic_relaxation_settles_on_the_static_shape() {
    let config = deepsea_core::test_support::paper_config();
    let anchor = default_anchor(&config);
    for (label, current) in [("cross", cross_current(0.2)), ("turning", turning_current(&config))] {
        let (statics, layout) = static_pipeline(&config, Vector3::zeros(), current, Some(anchor)).unwrap();
        let reference = statics.joint_forces();
        let mut chain = statics.clone();
        chain.contact.stiffness_n_m2 = 0.0;
        let first = layout.buffer_index + 1;
        let n = chain.len();
        for i in first..n {
            let s = (i - first) as f64 + 0.5;
            chain.state.position_m[i].y += 0.5 * (std::f64::consts::PI * s / (n - first) as f64).sin();
        }
        chain.invalidate_jacobian();
        let dt = config.solver.pipe_dt_s;
        let integrator = deepsea_core::physics::Integrator::from_solver(&config.solver);
        let damping_per_s = 0.05;
        let mut last = chain.state.position_m.clone();
        let mut t = 0.0;
        let mut settled = false;
        while t < 4000.0 {
            for _ in 0..(10.0 / dt).round() as usize {
                chain.step(dt, integrator).unwrap();
                let keep = 1.0 - damping_per_s * dt;
                chain.state.velocity_m_s.iter_mut().for_each(|v| *v *= keep);
                chain.state.angular_velocity_rad_s.iter_mut().for_each(|w| *w *= keep);
                t += dt;
            }
            let moved = chain.state.position_m.iter().zip(&last).map(|(p, q)| (p - q).norm()).fold(0.0, f64::max);
            last = chain.state.position_m.clone();
            if moved < 1e-4 {
                settled = true;
                break;
            }
        }
        assert!(settled, "{label}: the damped dynamic run did not settle in {t:.0} s");
        let off = chain
            .state
            .position_m
            .iter()
            .zip(&statics.state.position_m)
            .map(|(p, q)| (p - q).norm())
            .fold(0.0, f64::max);
        let forces = chain.joint_forces();
        let top = (forces.top_on_ship_n.norm() - reference.top_on_ship_n.norm()).abs() / reference.top_on_ship_n.norm();
        let miner =
            (forces.bottom_on_anchor_n - reference.bottom_on_anchor_n).norm() / reference.bottom_on_anchor_n.norm();
        println!("{label}: settled at {t:.0} s: largest position difference {off:.3e} m, top tension {top:.2e}, force on miner {miner:.2e} (relative)");
        assert!(off < 0.05, "{label}: largest position difference from the static shape {off:.3e} m");
        assert!(top < 5e-3, "{label}: top tension differs by {:.3} %", top * 100.0);
        assert!(miner < 5e-3, "{label}: hose force on the miner differs by {:.3} %", miner * 100.0);
    }
}
