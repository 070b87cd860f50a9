use super::integrator::perturb;
use super::*;

/// Five 10 m elements of the paper's hose (anisotropic connectors: torsion 1.56e4, bending
/// 2.3e4 N m/rad) with a 5 kN module on the third, hanging from a top joint, the bottom held by a
/// joint with torsion and (to exercise it too) bending springs, in still water.
fn short_hose() -> Chain {
    let mut config = crate::test_support::paper_config();
    config.hose.length_m = 50.0;
    config.hose.buoyancy_modules.truncate(1);
    config.hose.buoyancy_modules[0].arc_length_m = 23.0;
    config.hose.buoyancy_modules[0].net_buoyancy_n = 5e3;
    let ocean = Ocean { density_kg_m3: 1025.0, gravity_m_s2: 9.81, depth_m: 1e4, current: CurrentProfile::still() };
    let bodies = pipe_bodies(&config.hose, Part::Hose, 1200.0, &ocean);
    let lengths_m = config.hose.element_lengths_m();
    let n = lengths_m.len();
    let c = pipe_connector(&config.hose, lengths_m[0]);
    assert!(c.stiffness[3] != c.stiffness[4], "the test needs anisotropic rotational springs");
    let top = EndJoint {
        stiffness_n_m: c.stiffness[0],
        damping_n_s_m: 0.0,
        torsion_n_m_rad: c.stiffness[3],
        torsion_damping: 0.0,
        bending_n_m_rad: 0.0,
        reference: hanging_orientation(),
        point_m: Vector3::zeros(),
        velocity_m_s: Vector3::zeros(),
    };
    let contact = ContactModel { stiffness_n_m2: 0.0, friction_coefficient: 0.0, friction_speed_scale_m_s: 0.01 };
    let mut chain = Chain::hanging(bodies, vec![c; n - 1], top, ocean, contact);
    let mut bottom = top;
    bottom.bending_n_m_rad = 0.3 * c.stiffness[4];
    bottom.point_m = chain.bottom_point(n - 1);
    chain.bottom = Some(bottom);
    chain
}

/// The chain's potential energy, written independently of `assemble`: weight and module buoyancy,
/// the connectors' six springs (translations in body i's frame, ½ φᵀ K φ of the relative rotation),
/// the end joints' ½ k |gap|² and ½ φᵀ diag(k_t, k_b, k_b) φ.
fn potential_energy(chain: &Chain, s: &ChainState) -> f64 {
    let n = chain.len();
    let ax = |i: usize| s.orientation[i] * Vector3::x();
    let half = |i: usize| 0.5 * chain.bodies[i].length_m;
    let quadratic = |k: &[f64], v: &Vector3<f64>| 0.5 * (k[0] * v.x * v.x + k[1] * v.y * v.y + k[2] * v.z * v.z);
    let mut e = 0.0;
    for i in 0..n {
        e += chain.bodies[i].net_weight_n * s.position_m[i].z;
        for a in &chain.bodies[i].attachments {
            e -= a.net_buoyancy_n * (s.position_m[i] + ax(i) * a.offset_m).z;
        }
    }
    for (i, c) in chain.connectors.iter().enumerate() {
        let j = i + 1;
        let gap = (s.position_m[j] - ax(j) * half(j)) - (s.position_m[i] + ax(i) * half(i));
        e += quadratic(&c.stiffness[0..3], &(s.orientation[i].inverse() * gap));
        e += quadratic(&c.stiffness[3..6], &rotation_vector(&(s.orientation[i].inverse() * s.orientation[j])));
    }
    let joint = |j: &EndJoint, i: usize, sign: f64| {
        let gap = s.position_m[i] + ax(i) * (sign * half(i)) - j.point_m;
        let phi = rotation_vector(&(j.reference.inverse() * s.orientation[i]));
        0.5 * j.stiffness_n_m * gap.norm_squared()
            + quadratic(&[j.torsion_n_m_rad, j.bending_n_m_rad, j.bending_n_m_rad], &phi)
    };
    e += joint(&chain.top, 0, -1.0);
    if let Some(b) = &chain.bottom {
        e += joint(b, n - 1, 1.0);
    }
    e
}

/// The loads at rest are minus the gradient of the potential energy (central differences of the
/// energy in the same generalized coordinates: world translations, body-frame rotations) at a bent,
/// twisted 3D state: relative rotations of ~30° about skew axes, joints opened by centimetres.
/// Before the conservative rotational springs the moments missed it by ~ (k_b − k_t) |φ|² ≈ 1e3 N m.
#[test]
fn loads_are_the_energy_gradient() {
    let mut chain = short_hose();
    let n = chain.len();
    let mut q = hanging_orientation();
    let mut joint = Vector3::new(0.01, -0.02, 0.0);
    for i in 0..n {
        let turn = Vector3::new(0.3 + 0.05 * i as f64, -0.25, 0.3 - 0.1 * i as f64);
        if i > 0 {
            q *= UnitQuaternion::from_scaled_axis(turn);
        }
        let a = q * Vector3::x();
        let l = chain.bodies[i].length_m;
        chain.state.orientation[i] = q;
        chain.state.position_m[i] = joint + a * (0.5 * l);
        joint += a * l + Vector3::new(0.004 * i as f64, -0.01, 0.007);
    }
    let b = chain.bottom.as_mut().unwrap();
    b.point_m = joint;
    b.reference = q * UnitQuaternion::from_scaled_axis(Vector3::new(0.4, -0.3, 0.2));
    chain.top.reference = hanging_orientation() * UnitQuaternion::from_scaled_axis(Vector3::new(-0.5, 0.2, 0.1));
    let mut f = vec![Vector6::zeros(); n];
    chain.assemble(&chain.state, &mut f);
    // Central differences with h = 1e-6: truncation ~ h² × (third derivative, ≲ 1e8 N/m × 1 m) ≈ 1e-4,
    // round-off ~ 1e-16 |E| / h with |E| < 1e5 J ≈ 1e-5 (N or N m); the tolerance sits above both and
    // far below the old moment's error.
    let h = 1e-6;
    for i in 0..n {
        for dof in 0..6 {
            let (mut up, mut down) = (chain.state.clone(), chain.state.clone());
            perturb(&mut up, i, dof, h, false);
            perturb(&mut down, i, dof, -h, false);
            let numeric = -(potential_energy(&chain, &up) - potential_energy(&chain, &down)) / (2.0 * h);
            assert!(
                (numeric - f[i][dof]).abs() < 1e-2,
                "body {i} dof {dof}: -dE = {numeric:.6e}, load {:.6e}",
                f[i][dof]
            );
        }
    }
}

/// For an isotropic K, or a rotation about one of K's axes, the conservative moment is K φ: the old
/// per-axis moment, so the in-plane, torsion-free shapes are unchanged (to rounding).
#[test]
fn conservative_moment_is_k_phi_when_isotropic_or_about_an_axis() {
    let skew = Vector3::new(0.3, -0.4, 0.25);
    let iso = rotational_spring_moment(&skew, [2.0e4; 3]);
    assert!((iso - skew * 2.0e4).norm() < 1e-12 * iso.norm(), "{iso:?}");
    for axis in 0..3 {
        let mut phi = Vector3::zeros();
        phi[axis] = 0.5;
        let k = [1.56e4, 2.3e4, 2.7e4];
        let m = rotational_spring_moment(&phi, k);
        assert!((m - phi * k[axis]).norm() < 1e-12 * m.norm(), "axis {axis}: {m:?}");
    }
    // Anisotropic about a skew axis it is not: at first order it differs by ½ φ × Kφ.
    let k = [1.56e4, 2.3e4, 2.3e4];
    let old = Vector3::new(k[0] * skew.x, k[1] * skew.y, k[2] * skew.z);
    let m = rotational_spring_moment(&skew, k);
    assert!((m - old).norm() > 0.5 * (0.5 * skew.cross(&old)).norm());
}

/// The static stiffness is symmetric at a bent, twisted 3D equilibrium, as a conservative model's
/// Hessian is (in body-frame rotation coordinates it is not symmetric away from equilibrium, by terms
/// proportional to the unbalanced load). The bottom end is moved 3 m along, 6 m sideways, 0.6 m up (the hose still taut, 0.1 m slack),
/// and its torsion reference turned by 0.6 rad about the hose's axis.
#[test]
fn static_stiffness_is_symmetric_at_a_3d_equilibrium() {
    let mut chain = short_hose();
    let n = chain.len();
    let b = chain.bottom.as_mut().unwrap();
    let target = b.point_m + Vector3::new(3.0, 6.0, 0.6);
    b.reference *= UnitQuaternion::from_scaled_axis(Vector3::new(0.6, 0.0, 0.0));
    solve_static_to_anchor(&mut chain, target, 6, 60).unwrap();
    let k = chain.stiffness_matrix();
    let entry = |r: usize, c: usize| {
        let (bi, bj) = (r / 6, c / 6);
        let m = if bi == bj {
            &k.diag[bi]
        } else if bj == bi + 1 {
            &k.upper[bi]
        } else if bi == bj + 1 {
            &k.lower[bi]
        } else {
            return 0.0;
        };
        m[(r % 6, c % 6)]
    };
    // Central differences of loads (steps 1e-4 m, 1e-5 rad) with 1e8 N/m springs at coordinates of
    // ~50 m: round-off ~ 1e8 × 1e-14 m / 2e-5 ≈ 0.05 per entry, truncation below that; the old
    // moment's asymmetry is ~ (k_b − k_t) |φ| ≈ 1e3 N m/rad here.
    let mut worst = (0.0, 0, 0);
    for r in 0..6 * n {
        for c in r + 1..(6 * n).min(6 * (r / 6 + 2)) {
            let a = (entry(r, c) - entry(c, r)).abs();
            if a > worst.0 {
                worst = (a, r, c);
            }
        }
    }
    assert!(
        worst.0 < 1.0,
        "K - K^T = {:.3e} at (b{} d{}, b{} d{})",
        worst.0,
        worst.1 / 6,
        worst.1 % 6,
        worst.2 / 6,
        worst.2 % 6
    );
}

/// The implicit step's matrix M − dt C − dt² K equals the Jacobian of its residual
/// G(u) = M (u − u₀) − dt F(x₀ + dt u, u), checked by finite differences on a short pipe whose
/// hang-off has just been pulled aside.
#[test]
fn implicit_matrix_is_the_residual_jacobian() {
    let mut config = crate::test_support::paper_config();
    config.lift_pipe.length_m = 30.0;
    let (mut chain, layout) = build_pipeline(&config, Vector3::zeros(), CurrentProfile::still(), false);
    prestretch_hanging(&mut chain, layout.buffer_index + 1, 0.0);
    chain.solve_static(30).unwrap();
    chain.top.point_m.x += 0.01;
    chain.top.velocity_m_s.x = 0.1;
    // At u₀ = 0 the residual's positions are those the Jacobian was taken at. (With the chain already
    // moving, x₀ + dt u₀ tilts the stiff axial springs within the step, and the two differ by
    // k_axial × tilt: the nonlinearity that limits this linearly implicit step.)
    let dt = 0.1;
    let n = chain.len();
    let k = chain.finite_difference_jacobian(false);
    let c = chain.finite_difference_jacobian(true);
    let start = chain.state.clone();
    let u0: Vec<Vector6<f64>> = (0..n)
        .map(|i| {
            let (v, w) = (start.velocity_m_s[i], start.angular_velocity_rad_s[i]);
            Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z)
        })
        .collect();
    let masses: Vec<Matrix6<f64>> = (0..n).map(|i| chain.mass_block(i)).collect();
    let residual = |u: &[Vector6<f64>]| {
        let mut trial = start.clone();
        for i in 0..n {
            let v: Vector3<f64> = u[i].fixed_rows::<3>(0).into_owned();
            let w: Vector3<f64> = u[i].fixed_rows::<3>(3).into_owned();
            trial.velocity_m_s[i] = v;
            trial.angular_velocity_rad_s[i] = w;
            trial.position_m[i] = start.position_m[i] + v * dt;
            trial.orientation[i] = start.orientation[i] * UnitQuaternion::from_scaled_axis(w * dt);
        }
        let mut f = vec![Vector6::zeros(); n];
        chain.assemble(&trial, &mut f);
        (0..n).map(|i| masses[i] * (u[i] - u0[i]) - f[i] * dt).collect::<Vec<_>>()
    };
    let g0 = residual(&u0);
    for body in 0..n {
        for dof in 0..6 {
            let h = 1e-5;
            let mut u = u0.clone();
            u[body][dof] += h;
            let g1 = residual(&u);
            for row in body.saturating_sub(1)..(body + 2).min(n) {
                let numeric = (g1[row] - g0[row]) / h;
                let block = |m: &BlockTridiagonal| {
                    if row == body {
                        m.diag[row]
                    } else if row + 1 == body {
                        m.upper[row]
                    } else {
                        m.lower[row]
                    }
                };
                let mut a = -block(&c).column(dof) * dt - block(&k).column(dof) * (dt * dt);
                if row == body {
                    a += masses[row].column(dof);
                }
                let scale = numeric.amax().max(a.amax()).max(1.0);
                assert!(
                    (numeric - a).amax() < 1e-3 * scale,
                    "row {row} body {body} dof {dof}: numeric {numeric:?} vs {a:?}"
                );
            }
        }
    }
}

/// Largest entry of |analytic − central difference| in each of the four 3×3 parts of every block, over
/// the largest entry of that part in the whole matrix (the scale its round-off and truncation set).
fn worst_jacobian_mismatch(analytic: &BlockTridiagonal, numeric: &BlockTridiagonal) -> (f64, String) {
    let n = numeric.len();
    let blocks = |m: &BlockTridiagonal, i: usize| [m.diag[i], m.lower[i], m.upper[i]];
    let mut scale = [[0.0f64; 2]; 2];
    for i in 0..n {
        for b in blocks(numeric, i) {
            for (r, c) in [(0, 0), (0, 1), (1, 0), (1, 1)] {
                scale[r][c] = scale[r][c].max(b.fixed_view::<3, 3>(3 * r, 3 * c).amax());
            }
        }
    }
    let mut worst = (0.0, String::new());
    for i in 0..n {
        for (name, (a, f)) in
            ["diag", "lower", "upper"].iter().zip(blocks(analytic, i).into_iter().zip(blocks(numeric, i)))
        {
            for (r, c) in [(0, 0), (0, 1), (1, 0), (1, 1)] {
                let e = (a.fixed_view::<3, 3>(3 * r, 3 * c) - f.fixed_view::<3, 3>(3 * r, 3 * c)).amax()
                    / scale[r][c].max(1e-300);
                if e > worst.0 {
                    worst = (
                        e,
                        format!(
                            "{name}[{i}] part ({r},{c}): analytic {} numeric {}",
                            a.fixed_view::<3, 3>(3 * r, 3 * c),
                            f.fixed_view::<3, 3>(3 * r, 3 * c)
                        ),
                    );
                }
            }
        }
    }
    worst
}

/// Both closed-form Jacobians within 1e-6 of the largest entry of each part (see the test below).
fn assert_jacobians_match_central_differences(chain: &Chain) {
    let (k, c) = chain.analytic_jacobians(&chain.state);
    let (ek, wk) = worst_jacobian_mismatch(&k, &chain.finite_difference_jacobian(false));
    let (ec, wc) = worst_jacobian_mismatch(&c, &chain.finite_difference_jacobian(true));
    assert!(ek < 1e-6, "stiffness: {ek:.2e} at {wk}");
    assert!(ec < 1e-6, "damping: {ec:.2e} at {wc}");
}

/// A chain away from every special case: bodies displaced, turned and moving, a current that changes
/// with depth, one end on the seafloor, dampers in every joint.
fn disturbed_hose() -> Chain {
    let mut chain = short_hose();
    chain.ocean.current = CurrentProfile::new(&[
        crate::physics::CurrentPoint { depth_m: 0.0, speed_m_s: 0.6, direction_deg: 20.0 },
        crate::physics::CurrentPoint { depth_m: 80.0, speed_m_s: 0.1, direction_deg: 110.0 },
    ]);
    let n = chain.len();
    for i in 0..n {
        let f = i as f64 + 1.0;
        chain.state.position_m[i] += Vector3::new(0.01 * f, -0.007 * f, 0.004 * (f % 2.0));
        chain.state.orientation[i] *= UnitQuaternion::from_scaled_axis(Vector3::new(0.02 * f, -0.03, 0.015 * f));
        chain.state.velocity_m_s[i] = Vector3::new(0.2 - 0.05 * f, 0.1 * f, -0.03);
        chain.state.angular_velocity_rad_s[i] = Vector3::new(0.05, -0.02 * f, 0.03);
    }
    // The lowest body's bottom end 5 cm into the floor.
    let last = n - 1;
    let lowest = chain.bottom_point(last).z - chain.bodies[last].contact_radius_m;
    chain.ocean.depth_m = -(lowest + 0.05);
    chain.contact = ContactModel { stiffness_n_m2: 2e4, friction_coefficient: 0.4, friction_speed_scale_m_s: 0.05 };
    chain.top.damping_n_s_m = 3e4;
    chain.top.torsion_damping = 2e3;
    let bottom = chain.bottom.as_mut().expect("short_hose holds its bottom");
    bottom.damping_n_s_m = 1e4;
    bottom.torsion_damping = 1e3;
    bottom.point_m += Vector3::new(0.3, -0.2, 0.1);
    bottom.velocity_m_s = Vector3::new(0.1, 0.0, -0.05);
    chain.invalidate_jacobian();
    chain
}

/// The closed-form blocks are the derivatives of `assemble`: against central differences (1e-4 m,
/// 1e-5 rad), whose truncation error is ~1e-8 of an entry and round-off ~1e-16 |F| / 1e-5 — both far
/// below the 1e-6 of the largest entry allowed here.
#[test]
fn analytic_jacobians_match_central_differences() {
    let chain = disturbed_hose();
    assert!(chain.ocean.current.gradient_at(chain.state.position_m[2].z) != Vector3::zeros());
    assert_jacobians_match_central_differences(&chain);
}

/// The same on the paper's lift pipe and buffer hanging in a sheared current (120 bodies of the real
/// sizes, 1e8 N/m axial springs against 1e4 N m/rad bending).
#[test]
fn analytic_jacobians_match_on_the_paper_lift_pipe() {
    let config = crate::test_support::paper_config();
    let current = CurrentProfile::linear_in_depth(0.5, 0.1, 30.0, 60.0, config.water.depth_m);
    let (mut chain, layout) = build_pipeline(&config, Vector3::zeros(), current, false);
    prestretch_hanging(&mut chain, layout.buffer_index + 1, 0.0);
    for i in 0..chain.len() {
        chain.state.velocity_m_s[i] = Vector3::new(0.3, -0.1, 0.02 * (i % 3) as f64);
        chain.state.angular_velocity_rad_s[i] = Vector3::new(0.01, 0.002 * (i % 5) as f64, -0.003);
    }
    assert_jacobians_match_central_differences(&chain);
}

/// The rows a partial refresh remakes are those of the whole Jacobian, to the bit.
#[test]
fn partial_jacobian_rows_equal_the_full_ones() {
    let chain = disturbed_hose();
    let (k, c) = chain.analytic_jacobians(&chain.state);
    for first in 1..chain.len() {
        let (kp, cp) = chain.analytic_jacobians_from(&chain.state, first);
        for i in first..chain.len() {
            for (full, part) in [(&k, &kp), (&c, &cp)] {
                assert_eq!(
                    (full.diag[i], full.lower[i], full.upper[i]),
                    (part.diag[i], part.lower[i], part.upper[i]),
                    "row {i} from {first}"
                );
            }
        }
    }
}

#[test]
fn a_body_that_leaves_the_models_domain_is_named_with_the_inputs_that_set_it() {
    let mut chain = short_hose();
    assert!(chain.check_finite().is_ok());
    chain.state.velocity_m_s[2] = Vector3::new(0.0, 40.0, 0.0);
    let message = chain.check_finite().unwrap_err().to_string();
    assert!(message.starts_with("pipe body 2 (Hose) blew up"), "{message}");
    assert!(message.contains("[hose] and its buoyancy modules") && message.contains("solver.pipe_dt_s"), "{message}");
}

#[test]
fn a_pinned_hose_joint_drops_the_bending_springs_at_the_buffer_alone() {
    let mut config = crate::test_support::paper_config();
    let (clamped, layout) = build_pipeline(&config, Vector3::zeros(), CurrentProfile::still(), true);
    config.buffer.hose_joint = crate::config::HoseJoint::Pinned;
    let (pinned, _) = build_pipeline(&config, Vector3::zeros(), CurrentProfile::still(), true);
    let at_buffer = layout.buffer_index;
    for (i, (c, p)) in clamped.connectors.iter().zip(&pinned.connectors).enumerate() {
        if i == at_buffer {
            assert!(c.stiffness[4] > 0.0 && c.stiffness[5] > 0.0, "clamped: the hose's EI / l");
            assert_eq!(&p.stiffness[..4], &c.stiffness[..4]);
            assert_eq!([p.stiffness[4], p.stiffness[5], p.damping[4], p.damping[5]], [0.0; 4]);
        } else {
            assert_eq!(c, p, "connector {i}");
        }
    }
}

#[test]
fn hinged_module_joints_drop_the_bending_springs_at_the_modules_alone() {
    let mut config = crate::test_support::paper_config();
    config.hose.buoyancy_modules[0].arc_length_m = 130.0;
    config.hose.buoyancy_modules[1].arc_length_m = 270.0;
    let (continuous, layout) = build_pipeline(&config, Vector3::zeros(), CurrentProfile::still(), true);
    config.hose.module_joints = crate::config::ModuleJoints::Hinged;
    let (hinged, _) = build_pipeline(&config, Vector3::zeros(), CurrentProfile::still(), true);
    // Hose connector k (after the buffer's) joins hose elements k and k + 1: the joint at (k + 1) x 10 m.
    let at_modules = [layout.buffer_index + 13, layout.buffer_index + 27];
    for (i, (c, h)) in continuous.connectors.iter().zip(&hinged.connectors).enumerate() {
        if at_modules.contains(&i) {
            assert!(c.stiffness[4] > 0.0 && c.stiffness[5] > 0.0, "continuous: the hose's EI / l");
            assert_eq!(&h.stiffness[..4], &c.stiffness[..4]);
            assert_eq!([h.stiffness[4], h.stiffness[5], h.damping[4], h.damping[5]], [0.0; 4]);
        } else {
            assert_eq!(c, h, "connector {i}");
        }
    }
    // The modules hang on the element below each hinge, at its top end: at the hinge itself.
    for (arc, body) in [(130.0, layout.buffer_index + 14), (270.0, layout.buffer_index + 28)] {
        let a = &hinged.bodies[body].attachments;
        assert!(a.len() == 1 && (a[0].offset_m + 5.0).abs() < 1e-9, "the module at {arc} m");
    }
}
