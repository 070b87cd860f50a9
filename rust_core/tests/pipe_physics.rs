//! The discrete-element pipe against closed forms (MODEL.md §2): hanging-chain frequencies, cantilever,
//! axial stretch, inextensible catenary, and a weighted pipe in uniform current.

use deepsea_core::ocean::{CurrentPoint, CurrentProfile, Ocean};
use deepsea_core::pipe::*;
use nalgebra::{DMatrix, UnitQuaternion, Vector3};

fn vacuum(g: f64) -> Ocean {
    Ocean { density_kg_m3: 0.0, gravity_m_s2: g, depth_m: 1e6, current: CurrentProfile::still() }
}

fn no_contact() -> ContactModel {
    ContactModel { stiffness_n_m2: 0.0, friction_coefficient: 0.0, friction_speed_scale_m_s: 0.01 }
}

/// A uniform rod element: mass m, length l, weight m g.
fn rod(length_m: f64, mass_kg: f64, g: f64) -> Body {
    Body {
        part: Part::Hose,
        length_m,
        mass_kg,
        added_mass_normal_kg: 0.0,
        added_mass_axial_kg: 0.0,
        inertia_axial_kg_m2: mass_kg * 0.01,
        inertia_transverse_kg_m2: mass_kg * length_m * length_m / 12.0,
        net_weight_n: mass_kg * g,
        drag: Drag::Cylinder { diameter_m: 0.2, cd_normal: 0.0, cd_tangential: 0.0 },
        attachments: Vec::new(),
        contact_radius_m: 0.1,
    }
}

fn joint(k: f64, torsion: f64, bending: f64, point: Vector3<f64>, reference: UnitQuaternion<f64>) -> EndJoint {
    EndJoint {
        stiffness_n_m: k,
        damping_n_s_m: 0.0,
        torsion_n_m_rad: torsion,
        torsion_damping: 0.0,
        bending_n_m_rad: bending,
        reference,
        point_m: point,
        velocity_m_s: Vector3::zeros(),
    }
}

/// Pin-jointed chain connector: stiff axial and shear springs, torsion, no bending.
fn pin(k: f64, torsion: f64) -> Connector {
    Connector { stiffness: [k, k, k, torsion, 0.0, 0.0], damping: [0.0; 6] }
}

#[test]
fn hanging_chain_natural_frequencies() {
    // MODEL.md §2: ω_n = (α_n / 2) sqrt(g / L), α = 2.4048, 5.5201, 8.6537 (zeros of J0).
    let (n, length, g) = (60, 100.0, 9.81);
    let l = length / n as f64;
    let bodies: Vec<Body> = (0..n).map(|_| rod(l, 10.0 * l, g)).collect();
    let k = 1e9;
    let connectors = vec![pin(k, 1e3); n - 1];
    let top = joint(k, 1e3, 0.0, Vector3::zeros(), hanging_orientation());
    let mut chain = Chain::hanging(bodies, connectors, top, vacuum(g), no_contact());
    prestretch_hanging(&mut chain, n, 0.0);
    chain.solve_static(20).unwrap();
    let stiffness = chain.stiffness_matrix();
    let mass = chain.mass_matrix();
    let dim = 6 * n;
    let mut kd = DMatrix::<f64>::zeros(dim, dim);
    let mut minv_sqrt = DMatrix::<f64>::zeros(dim, dim);
    for i in 0..n {
        for (j, block) in [(i as isize - 1, &stiffness.lower[i]), (i as isize, &stiffness.diag[i]), (i as isize + 1, &stiffness.upper[i])] {
            if j >= 0 && (j as usize) < n {
                kd.view_mut((6 * i, 6 * j as usize), (6, 6)).copy_from(block);
            }
        }
        // Rod mass blocks are diagonal here (no added mass).
        for d in 0..6 {
            minv_sqrt[(6 * i + d, 6 * i + d)] = 1.0 / mass[i][(d, d)].sqrt();
        }
    }
    let a = &minv_sqrt * (-(&kd + kd.transpose()) * 0.5) * &minv_sqrt;
    let mut omegas: Vec<f64> = a.symmetric_eigenvalues().iter().filter(|&&e| e > 0.0).map(|e| e.sqrt()).collect();
    omegas.sort_by(|x, y| x.total_cmp(y));
    // Each pendulum mode swings in two planes: take every other of the lowest six.
    let measured = [omegas[0], omegas[2], omegas[4]];
    for (pair, w) in omegas[..6].chunks(2).zip(&measured) {
        assert!((pair[0] - pair[1]).abs() < 1e-6 * w, "planes swing alike: {pair:?}");
    }
    for (alpha, w) in [2.4048, 5.5201, 8.6537].iter().zip(measured) {
        let reference = alpha / 2.0 * (g / length).sqrt();
        let err = w / reference - 1.0;
        println!("hanging chain mode: {w:.5} rad/s vs {reference:.5} ({:+.3} %)", 100.0 * err);
        assert!(err.abs() < 0.03, "{err}");
    }
}

#[test]
fn cantilever_tip_deflection() {
    // F L³ / (3 E I) with EI/l rotational and 12 EI/l³ shear springs; weightless, horizontal.
    // A small load: the closed form is linear (tip deflection 0.15 % of the length).
    let (n, length, ei, force) = (150, 30.0, 2.0e5, 1.0);
    let l = length / n as f64;
    let bodies: Vec<Body> = (0..n).map(|_| rod(l, 1.0, 0.0)).collect();
    let c = Connector { stiffness: [1e9, 12.0 * ei / l.powi(3), 12.0 * ei / l.powi(3), 1e5, ei / l, ei / l], damping: [0.0; 6] };
    let along_x = UnitQuaternion::identity();
    let top = joint(1e9, 1e5, 1e9, Vector3::zeros(), along_x);
    let mut chain = Chain::hanging(bodies, vec![c; n - 1], top, vacuum(0.0), no_contact());
    for i in 0..n {
        chain.state.orientation[i] = along_x;
        chain.state.position_m[i] = Vector3::new((i as f64 + 0.5) * l, 0.0, 0.0);
    }
    // Tip load: a downward "buoyancy" at the free end.
    chain.bodies[n - 1].attachments.push(Attachment { offset_m: 0.5 * l, net_buoyancy_n: -force, cd_area_m2: 0.0 });
    chain.solve_static(30).unwrap();
    let tip = chain.bottom_point(n - 1);
    let reference = force * length.powi(3) / (3.0 * ei);
    let err = -tip.z / reference - 1.0;
    println!("cantilever tip {:.5} m vs F L^3/(3EI) {reference:.5} m ({:+.3} %)", -tip.z, 100.0 * err);
    assert!(err.abs() < 0.02, "{err}");
}

#[test]
fn axial_stretch_under_end_load() {
    let (n, length, ea, force) = (40, 200.0, 3.5e7, 5.0e4);
    let l = length / n as f64;
    let bodies: Vec<Body> = (0..n).map(|_| rod(l, 1.0, 0.0)).collect();
    let c = Connector { stiffness: [ea / l, 1e6, 1e6, 1e4, 1e4, 1e4], damping: [0.0; 6] };
    let top = joint(ea / l, 1e4, 0.0, Vector3::zeros(), hanging_orientation());
    let mut chain = Chain::hanging(bodies, vec![c; n - 1], top, vacuum(9.81), no_contact());
    chain.bodies[n - 1].attachments.push(Attachment { offset_m: 0.5 * l, net_buoyancy_n: -force, cd_area_m2: 0.0 });
    chain.solve_static(30).unwrap();
    // From the hang-off point: the top joint is the first element's spring (N springs for N elements).
    let stretch = (chain.top.point_m - chain.bottom_point(n - 1)).norm() - length;
    let reference = force * length / ea;
    let err = stretch / reference - 1.0;
    println!("axial stretch {stretch:.6} m vs F L/(EA) {reference:.6} m ({:+.4} %)", 100.0 * err);
    assert!(err.abs() < 0.01, "{err}");
}

#[test]
fn inextensible_catenary() {
    // Both ends pinned at the same height, span S, length L: z = a cosh((x - S/2)/a) - a cosh(S/(2a)),
    // with L = 2 a sinh(S/(2a)).
    let (n, length, span, g, mass_per_m) = (80, 120.0, 80.0, 9.81, 20.0);
    let l = length / n as f64;
    let bodies: Vec<Body> = (0..n).map(|_| rod(l, mass_per_m * l, g)).collect();
    // Stiff enough to be inextensible (stretch ~1e-5 of the length), soft enough for Newton's steps.
    let k = 1e8;
    let start = Vector3::new(0.0, 0.0, 0.0);
    let end = Vector3::new(span, 0.0, 0.0);
    let mut chain = Chain::hanging(bodies, vec![pin(k, 1e3); n - 1], joint(k, 1e3, 0.0, start, hanging_orientation()), vacuum(g), no_contact());
    // Start from a parabola of the right length, not from the answer.
    let parabola_length = |sag: f64| {
        let m = 2000;
        (0..m)
            .map(|k| {
                let (x0, x1) = (span * k as f64 / m as f64, span * (k + 1) as f64 / m as f64);
                let z = |x: f64| -sag * (1.0 - (2.0 * x / span - 1.0).powi(2));
                (x1 - x0).hypot(z(x1) - z(x0))
            })
            .sum::<f64>()
    };
    let (mut lo, mut hi) = (0.0, span);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if parabola_length(mid) > length { hi = mid } else { lo = mid }
    }
    let sag = 0.5 * (lo + hi);
    let shape = |x: f64| -sag * (1.0 - (2.0 * x / span - 1.0).powi(2));
    let mut points = vec![start];
    let mut x = 0.0;
    // Joints 1e-4 apart beyond the element length: the chain starts in tension, so its out-of-plane
    // sway (no bending, no tension: no stiffness) is held from the first Newton step.
    let pitch = l * (1.0 + 1e-4);
    for _ in 0..n {
        // Walk the parabola by chord `pitch` (numerically).
        let mut step = pitch;
        for _ in 0..50 {
            let p = Vector3::new(x + step, 0.0, shape(x + step));
            let d = (p - points.last().unwrap()).norm();
            step *= pitch / d;
        }
        x += step;
        points.push(Vector3::new(x, 0.0, shape(x)));
    }
    let mut previous = hanging_orientation();
    for i in 0..n {
        let dir = (points[i + 1] - points[i]).normalize();
        let q = UnitQuaternion::rotation_between(&(previous * Vector3::x()), &dir).unwrap() * previous;
        chain.state.orientation[i] = q;
        chain.state.position_m[i] = 0.5 * (points[i] + points[i + 1]);
        previous = q;
    }
    chain.bottom = Some(joint(k, 1e3, 0.0, end, previous));
    chain.solve_static(100).unwrap();
    let mut lo = 1.0;
    let mut hi = 1e4;
    for _ in 0..200 {
        let a = 0.5 * (lo + hi);
        if 2.0 * a * (span / (2.0 * a)).sinh() > length { lo = a } else { hi = a }
    }
    let a = 0.5 * (lo + hi);
    let mut worst: f64 = 0.0;
    for i in 0..n {
        let p = chain.bottom_point(i);
        let z_ref = a * ((p.x - span / 2.0) / a).cosh() - a * (span / (2.0 * a)).cosh();
        worst = worst.max((p.z - z_ref).abs());
    }
    println!("catenary: worst node error {worst:.4} m on a {span} m span ({:.3} % of span)", 100.0 * worst / span);
    assert!(worst < 0.01 * span, "{worst}");
}

#[test]
fn weighted_pipe_in_uniform_current() {
    // tan θ_top = (F_b + q L) / (W_b + w L): global balance of a pipe with a bottom weight.
    let config = deepsea_core::test_support::paper_config();
    let speed = 0.5;
    let current = CurrentProfile::new(&[CurrentPoint { depth_m: 0.0, speed_m_s: speed, direction_deg: 0.0 }]);
    let (mut chain, layout) = build_pipeline(&config, Vector3::zeros(), current, false);
    prestretch_hanging(&mut chain, layout.buffer_index + 1, 0.0);
    chain.solve_static(50).unwrap();
    let rho = config.water.density_kg_m3;
    let lift = &config.lift_pipe;
    let q = 0.5 * rho * lift.cd_normal * lift.outer_diameter_m * speed * speed;
    let f_b = 0.5 * rho * config.buffer.cd * config.buffer.drag_area_m2 * speed * speed;
    let w_total: f64 = chain.bodies.iter().map(|b| b.net_weight_n).sum();
    let reference = ((f_b + q * lift.length_m) / w_total).atan();
    let top = chain.joint_forces().top_on_ship_n;
    let force_angle = (top.x.hypot(top.y) / -top.z).atan();
    let axis = chain.bottom_point(0) - chain.top_point(0);
    let element_angle = (axis.x.hypot(axis.y) / -axis.z).atan();
    println!(
        "pipe in current: top force angle {:.4} deg, top element {:.4} deg vs reference {:.4} deg",
        force_angle.to_degrees(),
        element_angle.to_degrees(),
        reference.to_degrees()
    );
    assert!((force_angle / reference - 1.0).abs() < 0.02);
    assert!((element_angle / reference - 1.0).abs() < 0.02);
}

#[test]
fn pipe_on_the_seafloor_rests_at_its_contact_sinkage_and_creeps_under_a_current() {
    // A 20 m pipe of 10 kg/m lying along y on the floor, a 0.3 m/s current along x. Closed forms: the
    // contact carries w per metre at penetration w/k; the regularised friction μ N v/sqrt(v² + s²) balances
    // the normal drag q = ½ ρ C_d D (U − v)² at the creep speed v.
    let (n, l, mass_per_m, g) = (10, 2.0, 10.0, 9.81);
    let (k, mu, s, speed, rho, cd, d) = (3.5e4, 0.3, 0.05, 0.3, 1025.0, 1.2, 0.2);
    let mut bodies: Vec<Body> = (0..n).map(|_| rod(l, mass_per_m * l, g)).collect();
    for b in &mut bodies {
        b.drag = Drag::Cylinder { diameter_m: d, cd_normal: cd, cd_tangential: 0.0 };
        b.contact_radius_m = 0.5 * d;
    }
    let ocean = Ocean {
        density_kg_m3: rho,
        gravity_m_s2: g,
        depth_m: 100.0,
        current: CurrentProfile::new(&[CurrentPoint { depth_m: 0.0, speed_m_s: speed, direction_deg: 0.0 }]),
    };
    let contact = ContactModel { stiffness_n_m2: k, friction_coefficient: mu, friction_speed_scale_m_s: s };
    let along_y = UnitQuaternion::rotation_between(&Vector3::x(), &Vector3::y()).unwrap();
    // A free top end: the joint carries nothing.
    let top = joint(0.0, 0.0, 0.0, Vector3::zeros(), along_y);
    let mut chain = Chain::hanging(bodies, vec![pin(1e7, 1e3); n - 1], top, ocean, contact);
    let w = mass_per_m * g;
    let z_rest = -100.0 + 0.5 * d - w / k;
    for i in 0..n {
        chain.state.orientation[i] = along_y;
        chain.state.position_m[i] = Vector3::new(0.0, (i as f64 + 0.5) * l, z_rest + 0.001);
    }
    let dt = 2e-4;
    let (mut z_sum, mut v_sum, mut count) = (0.0, 0.0, 0);
    for step in 0..(30.0 / dt) as usize {
        chain.top.point_m = chain.top_point(0);
        chain.step(dt, Integrator::Explicit).unwrap();
        if step as f64 * dt > 20.0 {
            z_sum += chain.state.position_m.iter().map(|p| p.z).sum::<f64>() / n as f64;
            v_sum += chain.state.velocity_m_s.iter().map(|v| v.x).sum::<f64>() / n as f64;
            count += 1;
        }
    }
    let penetration = -100.0 + 0.5 * d - z_sum / count as f64;
    let creep = v_sum / count as f64;
    // Creep speed from q(U − v) = μ w v / sqrt(v² + s²), by bisection.
    let (mut lo, mut hi) = (0.0, speed);
    for _ in 0..200 {
        let v: f64 = 0.5 * (lo + hi);
        let drag = 0.5 * rho * cd * d * (speed - v).powi(2);
        if mu * w * v / (v * v + s * s).sqrt() > drag { hi = v } else { lo = v }
    }
    let creep_ref = 0.5 * (lo + hi);
    println!(
        "pipe on the floor: penetration {:.5} m vs w/k {:.5} m; creep {:.5} m/s vs {:.5} m/s",
        penetration,
        w / k,
        creep,
        creep_ref
    );
    assert!((penetration / (w / k) - 1.0).abs() < 0.01);
    assert!((creep / creep_ref - 1.0).abs() < 0.01);
}

/// Gravity and buoyancy are vertical and the seafloor is flat, so the static pipeline with its hose end
/// turned about the ship by an angle is the unturned one turned by that angle (an exact symmetry). The
/// static solver converges only in the vertical plane of world x, so this also checks that a hose end
/// anywhere else (a yawed miner, a ship off the lane's line) is solved at all.
#[test]
fn static_pipeline_turned_about_the_ship_is_the_turned_shape() {
    use deepsea_core::ocean::{CurrentPoint, CurrentProfile};
    use deepsea_core::pipe::static_pipeline;
    use nalgebra::{UnitQuaternion, Vector3};

    let config = deepsea_core::test_support::paper_config();
    let ship = Vector3::new(-50.0, 3.0, 0.0);
    let end = Vector3::new(-4.5, 3.0, -997.0);
    // A current in the plane of the shape, turned with it.
    let current = |direction_deg: f64| CurrentProfile::new(&[CurrentPoint { depth_m: 0.0, speed_m_s: 0.05, direction_deg }]);
    let (reference, _) = static_pipeline(&config, ship, current(0.0), Some(end)).unwrap();
    for angle_deg in [0.5f64, 30.0, 135.0, -100.0] {
        let turn = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), angle_deg.to_radians());
        let turned_end = ship + turn * (end - ship);
        let (chain, _) = static_pipeline(&config, ship, current(angle_deg), Some(turned_end)).unwrap();
        for i in 0..chain.len() {
            let expected = ship + turn * (reference.state.position_m[i] - ship);
            assert!((chain.state.position_m[i] - expected).norm() < 1e-6, "{angle_deg} deg, body {i}");
            assert!(chain.state.orientation[i].angle_to(&(turn * reference.state.orientation[i])) < 1e-9);
        }
        let force = chain.joint_forces().bottom_on_anchor_n;
        let expected = turn * reference.joint_forces().bottom_on_anchor_n;
        assert!((force - expected).norm() < 1e-6 * expected.norm(), "{angle_deg} deg: {force:?} vs {expected:?}");
        assert_eq!(chain.bottom.as_ref().unwrap().point_m, turned_end);
    }
}
