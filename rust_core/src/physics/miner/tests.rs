use super::assembly::add_point_force;
use super::integrator::NEWTON_TOLERANCE_M_S;
use super::*;
use crate::test_support::paper_config;

#[test]
fn drive_lag_is_first_order() {
    let mut c = paper_config();
    c.miner.drive.max_acceleration_m_s2 = 1e9;
    let mut miner = Miner::new(&c);
    let dt = 0.001;
    for _ in 0..500 {
        miner.advance_drive([0.8, -0.4], dt);
    }
    // One time constant (0.5 s): 1 - 1/e of the step.
    let expected = 1.0 - (-1.0f64).exp();
    assert!((miner.state.track_speed_m_s[LEFT] / 0.8 - expected).abs() < 1e-9);
    assert!((miner.state.track_speed_m_s[RIGHT] / -0.4 - expected).abs() < 1e-9);
}

#[test]
fn drive_rate_and_speed_limits() {
    let mut c = paper_config();
    c.miner.drive.time_constant_s = 0.0;
    let mut miner = Miner::new(&c);
    let info = miner.advance_drive([0.9, 0.0], 0.1);
    assert!(!info.command_clipped);
    assert!((miner.state.track_speed_m_s[LEFT] - 0.05).abs() < 1e-12, "0.5 m/s² for 0.1 s");
    for _ in 0..100 {
        let info = miner.advance_drive([2.0, 0.0], 0.1);
        assert!(info.command_clipped, "beyond max_speed_m_s is flagged");
    }
    assert_eq!(miner.state.track_speed_m_s[LEFT], 1.0);
}

/// The analytic Jacobian that the implicit step uses matches central differences of the
/// generalized force, away from the hump's falling branch (left out on purpose).
#[test]
fn jacobian_matches_finite_differences() {
    let c = paper_config();
    let floor = Seafloor::flat_at_depth(c.water.depth_m);
    let mut miner = Miner::new(&c);
    // Slips of ±0.1 % (one track driving, one braking) keep every element on the hump's rising side.
    miner.state.track_speed_m_s = [0.5, 0.499];
    miner.state.velocity_m_s = Vector3::new(0.4995 * 0.3f64.cos(), 0.4995 * 0.3f64.sin(), 0.0005);
    miner.state.angular_velocity_rad_s = Vector3::new(0.0002, -0.0001, 0.0001);
    miner.state.orientation = UnitQuaternion::from_euler_angles(0.001, -0.0005, 0.3);
    let mut loads = MinerLoads::default();
    // Only velocities are perturbed below, so every assembly shares this pose.
    let pose = miner.pose_terms(&floor, Default::default());
    let analytic = miner.assemble(&pose, &mut loads).stiffness.jacobian(&pose);
    let h = 1e-7;
    for col in 0..6 {
        let mut plus = miner.clone();
        let mut minus = miner.clone();
        if col < 3 {
            plus.state.velocity_m_s[col] += h;
            minus.state.velocity_m_s[col] -= h;
        } else {
            plus.state.angular_velocity_rad_s[col - 3] += h;
            minus.state.angular_velocity_rad_s[col - 3] -= h;
        }
        let fp = plus.assemble(&pose, &mut loads).force;
        let fm = minus.assemble(&pose, &mut loads).force;
        let numeric = (fp - fm) / (2.0 * h);
        for row in 0..6 {
            let a = analytic[(row, col)];
            let n = numeric[row];
            let scale = analytic.column(col).amax().max(numeric.amax());
            assert!((a - n).abs() <= 1e-4 * scale, "J[{row},{col}] analytic {a} vs numeric {n} (scale {scale})");
        }
    }
}

/// The generalized force rebuilt point by point from the loads the assembly reports checks the assembly's
/// per-track sums in s, which the finite-difference test (both sides sharing them) cannot.
#[test]
fn generalized_force_is_the_sum_of_its_point_loads() {
    let c = paper_config();
    let floor = Seafloor::flat_at_depth(c.water.depth_m);
    let mut miner = Miner::new(&c);
    miner.state.track_speed_m_s = [0.6, 0.3];
    miner.state.velocity_m_s = Vector3::new(0.35, 0.12, 0.001);
    miner.state.angular_velocity_rad_s = Vector3::new(0.003, -0.002, 0.04);
    miner.state.orientation = UnitQuaternion::from_euler_angles(0.002, -0.001, 0.7);
    miner.external = Some(PointLoad {
        force_world_n: Vector3::new(1500.0, -800.0, 9000.0),
        point_body_m: Vector3::new(1.2, 0.3, 1.8),
    });
    let p = &miner.params;
    let pose = miner.pose_terms(&floor, Default::default());
    let mut loads = MinerLoads::default();
    let force = miner.assemble(&pose, &mut loads).force;
    assert_eq!(loads.elements_in_contact, 2 * p.elements_per_track, "every element in contact");

    let rotation = pose.rotation;
    let mut expected = Vector6::zeros();
    let per_track = [LEFT, RIGHT].map(|track| {
        let mut sum = Vector6::zeros();
        for e in &loads.elements[track * p.elements_per_track..(track + 1) * p.elements_per_track] {
            let r = Vector3::new(e.s_m, p.track_y_m[track], p.track_bottom_z_m);
            let local = Vector3::new(e.longitudinal_n + e.grouser_n, e.lateral_n + e.side_bulldozing_n, e.normal_n);
            add_point_force(&mut sum, &rotation, &r, &(pose.basis * local));
        }
        let t = &loads.tracks[track];
        let along =
            -(t.compaction_n + t.front_bulldozing_n + t.internal_n) * p.sediment.smooth_sign(t.ground_speed_m_s).0;
        let s_mid = 0.5 * (p.contact_rear_s_m + p.contact_front_s_m);
        add_point_force(
            &mut sum,
            &rotation,
            &Vector3::new(s_mid, p.track_y_m[track], p.track_bottom_z_m),
            &(pose.frame[0] * along),
        );
        sum
    });
    expected += per_track[LEFT] + per_track[RIGHT];
    add_point_force(&mut expected, &rotation, &Vector3::zeros(), &(rotation * loads.drag_body_n));
    expected[2] -= p.submerged_weight_n;
    let ext = miner.external.expect("set above");
    add_point_force(&mut expected, &rotation, &ext.point_body_m, &ext.force_world_n);
    // The sums in s reorder a few dozen products of forces of up to 1e5 N at levers of a few metres.
    let scale = expected.amax();
    assert!((force - expected).amax() <= 1e-12 * scale, "assembled {force:?} against point by point {expected:?}");
    assert!(
        per_track[LEFT][5].abs() > 1e3 && per_track[LEFT][3].abs() > 1e2,
        "the tracks carry torques about every axis: {per_track:?}"
    );
}

/// The loads a step leaves are those of the velocities it solved for, not of a losing Newton start: a hint
/// 0.2 m/s off loses to the step's start on a steady straight and to the drive's guess after a command step.
#[test]
fn a_step_leaves_the_loads_of_its_solution_not_of_a_losing_start() {
    let c = paper_config();
    let floor = Seafloor::flat_at_depth(c.water.depth_m);
    for (case, command) in [("steady", [0.3, 0.3]), ("command stepped up", [0.301, 0.301])] {
        let mut miner = Miner::new(&c);
        for _ in 0..600 {
            miner.step(&floor, [0.3, 0.3], 0.01).unwrap();
        }
        // Exactly at the command, so the steady case's drive does not change within the step.
        miner.state.track_speed_m_s = [0.3, 0.3];
        let before = miner.state;
        let mut far_off = generalized_velocity(&before);
        far_off[0] += 0.2;
        miner.newton_hint = Some(far_off);
        let info = miner.step(&floor, command, 0.01).unwrap();
        // Only a winner that needed no line-search trial can show the wrong loads (a trial's are the last
        // evaluated either way), so this case must be one.
        assert_eq!((info.newton_iterations, info.substeps), (1, 1), "{case}: the step's first correction converged");
        // Backward Euler's loads: at the step's start pose, with the velocities the step ended with.
        let mut solved = miner.clone();
        solved.state = MinerState { position_m: before.position_m, orientation: before.orientation, ..miner.state };
        let pose = solved.pose_terms(&floor, Default::default());
        let thrust_at = |u: &Vector6<f64>| {
            let mut probe = solved.clone();
            set_generalized_velocity(&mut probe.state, u);
            let mut loads = MinerLoads::default();
            probe.assemble(&pose, &mut loads);
            [loads.tracks[LEFT].thrust_n, loads.tracks[RIGHT].thrust_n]
        };
        let u_end = generalized_velocity(&miner.state);
        let want = thrust_at(&u_end);
        // The loads are one Newton correction (under NEWTON_TOLERANCE_M_S) before the end: each thrust may move
        // by the sum of its changes over a tolerance in each component, doubled for the curvature.
        let mut allowed_n = [0.0; 2];
        for j in 0..6 {
            let mut u = u_end;
            u[j] += NEWTON_TOLERANCE_M_S;
            let moved = thrust_at(&u);
            for k in [LEFT, RIGHT] {
                allowed_n[k] += 2.0 * (moved[k] - want[k]).abs();
            }
        }
        for k in [LEFT, RIGHT] {
            let got = miner.loads().tracks[k].thrust_n;
            assert!(
                (got - want[k]).abs() <= allowed_n[k],
                "{case}, track {k}: thrust {got} N against {} N at the solution (allowed {} N)",
                want[k],
                allowed_n[k]
            );
        }
    }
}
