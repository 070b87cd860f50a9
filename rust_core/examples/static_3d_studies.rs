//! Studies of the static pipeline in three dimensions: why Newton's method does not converge out of the
//! ship-miner plane, and what the pseudo-transient solve does about it. Run one with
//! `cargo run --release -p deepsea_core --example static_3d_studies -- <study>` (no argument lists them).
//!
//! What the diagnostics showed on the default pipeline (miner 50 m from the ship, still water) with the
//! old, per-axis rotational springs (`diagnose_asymmetry` and `diagnose_isotropic_connectors` date from
//! then; today the first finds K symmetric and the second no difference):
//! - the static stiffness at the in-plane equilibrium is not singular (smallest singular value 0.68 in
//!   end-displacement units against 1.5e9; finite-difference noise is far below that): the softest
//!   direction is the hose's lateral displacement with its twist, hose elements 22-30 around the second
//!   buoyancy module;
//! - but it is indefinite out of the plane: three lateral-torsional directions of the hose between the
//!   sag and the second module (bodies 88-108) have negative stiffness (eigenvalues of the symmetric part
//!   of -K: -7.7, -4.5, -1.9), so the in-plane shape is a saddle and Newton's steps out of the plane
//!   are huge (a 0.01 m/s cross current's 0.8 N residual gives a 0.36 m first step) and wander;
//! - K is not symmetric where a conservative model's would be: the largest K - K^T entries (1e4 N m/rad)
//!   couple torsion with out-of-plane bending of the very bodies carrying the modules (93-94, 106-107),
//!   where the hose kinks most: the connectors' rotational springs apply k * phi (rotation vector, per
//!   axis) as the moment, which is the gradient of an energy only when the torsion and bending stiffness
//!   are equal (the hose's are 1.56e4 and 2.3e4 N m/rad);
//! - making the hose's torsion springs as stiff as the bending ones (so k phi is conservative) leaves two
//!   negative directions (-5.6): the non-conservative moment is part of the cause, not all of it. Not the
//!   buffer's yaw, the gimbal or finite-difference noise: none of them appears in the soft directions.
//!
//! With the conservative rotational springs (pipe::rotational_spring_moment): K at the in-plane
//! equilibrium is symmetric (6e-10 relative) and two negative directions remain (-6.2, -3.4, lateral
//! swing of the hose between the sag and the second module with some twist). They are physical to the
//! model, not numerical: the generalized eigenproblem (-K, M) gives growth rates 0.116 and 0.048 1/s,
//! 0.118 and 0.046 with 5 m hose elements instead of 10 (refinement keeps them), and the dynamic model
//! run from the in-plane shape with the hose offset 1 mm sideways, no current, drifts away at that rate
//! (1 mm -> 1 cm at 40 s -> 0.87 m at 80 s, x10 per 20 s = 0.115 1/s) and settles ~8.6 m to the side with
//! little twist (`diagnose_in_plane_stability`). The in-plane shape in still water is a saddle between
//! two mirror-image stable shapes; a current across the plane has to be solved towards one of them.
//! `Chain::solve_static_pseudo_transient` does that by keeping its pseudo time step where the step
//! matrix is positive definite (inertia of the block factorization), so it moves downhill off the
//! saddle; with the shift on the hose alone, 999 of 1000 draws of `deepsea bench static` converge.

use deepsea_core::physics::*;
use deepsea_core::test_support::default_hose_anchor as default_anchor;
use nalgebra::{DMatrix, Vector3};

fn dense(k: &deepsea_core::math::BlockTridiagonal) -> DMatrix<f64> {
    let n = k.len();
    let mut m = DMatrix::zeros(6 * n, 6 * n);
    for i in 0..n {
        m.view_mut((6 * i, 6 * i), (6, 6)).copy_from(&k.diag[i]);
        if i > 0 {
            m.view_mut((6 * i, 6 * (i - 1)), (6, 6)).copy_from(&k.lower[i]);
        }
        if i + 1 < n {
            m.view_mut((6 * i, 6 * (i + 1)), (6, 6)).copy_from(&k.upper[i]);
        }
    }
    m
}

/// Rotations scaled to the displacement they give at a body's ends (as Newton's step size measures them).
fn end_scaling(chain: &Chain) -> DMatrix<f64> {
    let n = chain.len();
    let mut d = DMatrix::identity(6 * n, 6 * n);
    for i in 0..n {
        for r in 3..6 {
            d[(6 * i + r, 6 * i + r)] = 2.0 / chain.bodies[i].length_m;
        }
    }
    d
}

/// Diagnostic: the smallest singular values of the static stiffness of the default pipeline and the
/// bodies and coordinates their right singular vectors move.
fn diagnose_static_stiffness() {
    let config = deepsea_core::test_support::paper_config();
    let anchor = default_anchor(&config);
    let (chain, layout) = static_pipeline(&config, Vector3::zeros(), CurrentProfile::still(), Some(anchor)).unwrap();
    println!("layout {layout:?}, bodies {}", chain.len());
    let k = dense(&chain.stiffness_matrix());
    let n = chain.len();
    let d = end_scaling(&chain);
    let ks = &k * &d;
    let svd = ks.clone().svd(true, true);
    let mut order: Vec<usize> = (0..6 * n).collect();
    order.sort_by(|a, b| svd.singular_values[*a].total_cmp(&svd.singular_values[*b]));
    let vt = svd.v_t.as_ref().unwrap();
    println!("largest {:.3e}", svd.singular_values.max());
    for &s in order.iter().take(8) {
        let v = vt.row(s);
        let mut parts: Vec<(usize, f64)> = (0..6 * n).map(|j| (j, v[j].abs())).collect();
        parts.sort_by(|a, b| b.1.total_cmp(&a.1));
        let desc: Vec<String> = parts.iter().take(8).map(|(j, a)| format!("b{}d{}:{:.2}", j / 6, j % 6, a)).collect();
        let mut dof_share = [0.0; 6];
        for j in 0..6 * n {
            dof_share[j % 6] += v[j] * v[j];
        }
        println!(
            "sigma {:.3e}  dof shares {:?}  {}",
            svd.singular_values[s],
            dof_share.map(|x| (x * 100.0).round() / 100.0),
            desc.join(" ")
        );
    }
}

fn diagnose_cross_current() {
    let config = deepsea_core::test_support::paper_config();
    let anchor = default_anchor(&config);
    for (label, direction, speed) in [("along", 0.0, 0.1), ("cross", 90.0, 0.1), ("cross small", 90.0, 1e-4)] {
        let current = CurrentProfile::new(&[CurrentPoint { depth_m: 0.0, speed_m_s: speed, direction_deg: direction }]);
        let r = static_pipeline(&config, Vector3::zeros(), current, Some(anchor));
        println!("{label}: {:?}", r.as_ref().err());
    }
}

/// Diagnostic: the non-restoring directions (eigenvalues of the symmetric part of -K that are not
/// positive) at the laid-out start and at the in-plane equilibrium, split into in-plane and
/// out-of-plane parts.
fn diagnose_indefinite_directions() {
    let config = deepsea_core::test_support::paper_config();
    let anchor = default_anchor(&config);
    let (mut chain, layout) = build_pipeline(&config, Vector3::zeros(), CurrentProfile::still(), true);
    attach_hose_end(&mut chain, &layout, &config, anchor).unwrap();
    let report = |chain: &Chain, label: &str| {
        let n = chain.len();
        let mut k = -dense(&chain.stiffness_matrix());
        let d = end_scaling(chain);
        k = &d * &k * &d;
        let asym = (&k - k.transpose()).abs().max() / k.abs().max();
        let sym = (&k + k.transpose()) * 0.5;
        let eig = sym.symmetric_eigen();
        let mut order: Vec<usize> = (0..6 * n).collect();
        order.sort_by(|a, b| eig.eigenvalues[*a].total_cmp(&eig.eigenvalues[*b]));
        let negatives = eig.eigenvalues.iter().filter(|l| **l <= 0.0).count();
        println!("{label}: asymmetry {asym:.2e}, non-positive eigenvalues {negatives}");
        for &s in order.iter().take(6) {
            let v = eig.eigenvectors.column(s);
            // Out of plane: world y translation of every body; rotations about body x (torsion) and the
            // body axis normal to the plane.
            let mut share = [0.0; 6];
            for j in 0..6 * n {
                share[j % 6] += v[j] * v[j];
            }
            let mut parts: Vec<(usize, f64)> = (0..6 * n).map(|j| (j, v[j].abs())).collect();
            parts.sort_by(|a, b| b.1.total_cmp(&a.1));
            let desc: Vec<String> =
                parts.iter().take(6).map(|(j, a)| format!("b{}d{}:{:.2}", j / 6, j % 6, a)).collect();
            println!(
                "  lambda {:.3e} shares {:?} {}",
                eig.eigenvalues[s],
                share.map(|x| (x * 100.0).round() / 100.0),
                desc.join(" ")
            );
        }
    };
    report(&chain, "laid-out start");
    solve_static_to_anchor(&mut chain, anchor, 4, 80).unwrap();
    report(&chain, "in-plane equilibrium");
}

/// Diagnostic: where the static stiffness at the still-water equilibrium is not symmetric (a
/// conservative model's is), largest entries of K - K^T.
fn diagnose_asymmetry() {
    let config = deepsea_core::test_support::paper_config();
    let anchor = default_anchor(&config);
    let (chain, _) = static_pipeline(&config, Vector3::zeros(), CurrentProfile::still(), Some(anchor)).unwrap();
    let k = dense(&chain.stiffness_matrix());
    let a = &k - k.transpose();
    let mut entries: Vec<(usize, usize, f64)> = Vec::new();
    for r in 0..a.nrows() {
        for c in (r + 1)..a.ncols() {
            entries.push((r, c, a[(r, c)].abs()));
        }
    }
    entries.sort_by(|x, y| y.2.total_cmp(&x.2));
    for (r, c, v) in entries.iter().take(16) {
        println!(
            "K[b{} d{}, b{} d{}] - transpose = {:.3e} (K {:.3e}, {:.3e})",
            r / 6,
            r % 6,
            c / 6,
            c % 6,
            v,
            k[(*r, *c)],
            k[(*c, *r)]
        );
    }
}

/// Diagnostic: the same with the hose's torsion springs as stiff as its bending ones (an isotropic
/// rotational spring, for which k phi is the gradient of k |phi|^2 / 2, so conservative).
fn diagnose_isotropic_connectors() {
    let config = deepsea_core::test_support::paper_config();
    let anchor = default_anchor(&config);
    for (label, dir, speed) in [("still", 0.0, 0.0), ("cross 0.1", 90.0, 0.1), ("cross 0.5", 90.0, 0.5)] {
        let current = CurrentProfile::new(&[CurrentPoint { depth_m: 0.0, speed_m_s: speed, direction_deg: dir }]);
        let (mut chain, layout) = build_pipeline(&config, Vector3::zeros(), current, true);
        for c in chain.connectors.iter_mut() {
            c.stiffness[3] = c.stiffness[4];
        }
        attach_hose_end(&mut chain, &layout, &config, anchor).unwrap();
        let r = solve_static_to_anchor(&mut chain, anchor, 4, 80);
        let k = -dense(&chain.stiffness_matrix());
        let d = end_scaling(&chain);
        let k = &d * &k * &d;
        let asym = (&k - k.transpose()).abs().max();
        let eig = ((&k + k.transpose()) * 0.5).symmetric_eigen();
        let negatives = eig.eigenvalues.iter().filter(|l| **l <= 0.0).count();
        println!(
            "{label}: solve {r:?}, asymmetry {asym:.2e}, non-positive {negatives}, min eig {:.3e}",
            eig.eigenvalues.min()
        );
    }
}

/// Diagnostic: Newton on the full 3D problem from the still-water in-plane equilibrium, the cross
/// current brought in over `steps` equal steps.
fn diagnose_continuation() {
    let config = deepsea_core::test_support::paper_config();
    let anchor = default_anchor(&config);
    for (speed_top, speed_bottom, steps) in
        [(0.1, 0.05, 1usize), (0.1, 0.05, 4), (0.5, 0.2, 1), (0.5, 0.2, 4), (0.5, 0.2, 10)]
    {
        let (mut chain, _) = static_pipeline(&config, Vector3::zeros(), CurrentProfile::still(), Some(anchor)).unwrap();
        let mut outcome = Ok(0);
        for k in 1..=steps {
            let f = k as f64 / steps as f64;
            chain.ocean.current = CurrentProfile::new(&[
                CurrentPoint { depth_m: 0.0, speed_m_s: f * speed_top, direction_deg: 90.0 },
                CurrentPoint { depth_m: 1000.0, speed_m_s: f * speed_bottom, direction_deg: 180.0 },
            ]);
            outcome = chain.solve_static(40);
            if outcome.is_err() {
                break;
            }
        }
        println!("{speed_top}/{speed_bottom} in {steps}: {outcome:?}");
    }
}

/// Diagnostic: is the in-plane still-water equilibrium physically unstable? Growth rates sqrt(-λ) of
/// the generalized eigenproblem (-K, M) at it (K symmetric there now), for the default 10 m hose
/// elements and for 5 m ones (a discretisation artefact would not survive the refinement); then the
/// dynamic model run from it with a 1 mm sideways offset of the hose and no current.
/// STABILITY_MODULES=joints moves the modules to their nearest 10 m joints (130 m and 270 m); =hinged also
/// hinges the hose there (`hose.module_joints`, the structure of MoorDyn's hose in the L2 comparison).
fn diagnose_in_plane_stability() {
    let modules = std::env::var("STABILITY_MODULES").unwrap_or_default();
    for element in [10.0, 5.0] {
        let mut config = deepsea_core::test_support::paper_config();
        config.hose.element_length_m = element;
        match modules.as_str() {
            "" => {}
            "joints" | "hinged" => {
                for m in &mut config.hose.buoyancy_modules {
                    m.arc_length_m = 10.0 * (m.arc_length_m / 10.0).round();
                }
                if modules == "hinged" {
                    config.hose.module_joints = deepsea_core::config::ModuleJoints::Hinged;
                }
            }
            other => panic!("STABILITY_MODULES={other}: not joints or hinged"),
        }
        let anchor = default_anchor(&config);
        let (mut chain, layout) =
            static_pipeline(&config, Vector3::zeros(), CurrentProfile::still(), Some(anchor)).unwrap();
        let n = chain.len();
        let k = -dense(&chain.stiffness_matrix());
        let k = (&k + k.transpose()) * 0.5;
        let mut w = DMatrix::zeros(6 * n, 6 * n);
        for (i, m) in chain.mass_matrix().iter().enumerate() {
            let e = m.symmetric_eigen();
            let inv_sqrt = e.eigenvectors
                * nalgebra::Matrix6::from_diagonal(&e.eigenvalues.map(|l| 1.0 / l.sqrt()))
                * e.eigenvectors.transpose();
            w.view_mut((6 * i, 6 * i), (6, 6)).copy_from(&inv_sqrt);
        }
        let a = &w * k * &w;
        let eig = a.symmetric_eigen();
        let mut ls: Vec<f64> = eig.eigenvalues.iter().copied().collect();
        ls.sort_by(f64::total_cmp);
        let rates: Vec<String> = ls
            .iter()
            .take(4)
            .map(|l| {
                if *l < 0.0 {
                    format!("growth {:.4} 1/s", (-l).sqrt())
                } else {
                    format!("omega {:.4} rad/s", l.sqrt())
                }
            })
            .collect();
        println!("hose elements {element} m ({} bodies): {}", layout.hose_elements, rates.join(", "));
        if element == 10.0 {
            let first = layout.buffer_index + 1;
            let start: Vec<f64> = chain.state.position_m.iter().map(|p| p.y).collect();
            for i in first..n {
                chain.state.position_m[i].y += 1e-3;
            }
            chain.invalidate_jacobian();
            let dt = config.solver.pipe_dt_s;
            let integrator = deepsea_core::physics::Integrator::from_solver(&config.solver);
            let mut t = 0.0;
            let mut next = 0.0;
            while t < 300.0 {
                if t >= next {
                    let off = (first..n).map(|i| (chain.state.position_m[i].y - start[i]).abs()).fold(0.0, f64::max);
                    let twist = (first..n - 1)
                        .map(|i| {
                            rotation_vector(&(chain.state.orientation[i].inverse() * chain.state.orientation[i + 1]))
                                .x
                                .abs()
                        })
                        .fold(0.0, f64::max);
                    println!("  t {t:6.1} s: max sideways offset {off:.4e} m, max connector twist {twist:.3e} rad");
                    next += 20.0;
                }
                chain.step(dt, integrator).unwrap();
                t += dt;
            }
        }
    }
}

/// Diagnostic: `deepsea bench static` without the Python build (draws from STATIC_DRAWS, default 100).
fn diagnose_bench_static() {
    let config = deepsea_core::test_support::paper_config();
    let draws = std::env::var("STATIC_DRAWS").ok().and_then(|s| s.parse().ok()).unwrap_or(100);
    let seed = std::env::var("STATIC_SEED").ok().and_then(|s| s.parse().ok()).unwrap_or(0);
    let r = deepsea_core::run::bench::bench_static(&config, draws, seed).unwrap();
    println!(
        "converged {} / {}, median {:.4} s, p95 {:.4} s, max {:.4} s",
        r.converged_count, r.draws, r.median_solve_s, r.p95_solve_s, r.max_solve_s
    );
    for f in &r.failures {
        println!("  {f:?}");
    }
}

/// Diagnostic: the hose's pull on the miner in still water at the in-plane equilibrium, horizontal
/// component along ship -> miner (positive: the hose pushes the miner away from the ship, i.e. its
/// low-tension sag is in compression), for ship-miner distances across the bench's range.
fn diagnose_hose_end_force() {
    let config = deepsea_core::test_support::paper_config();
    for distance in [20.0, 35.0, 50.0, 70.0, 100.0] {
        let anchor = Vector3::new(distance, 0.0, -config.water.depth_m + 3.0);
        let (chain, _) = static_pipeline(&config, Vector3::zeros(), CurrentProfile::still(), Some(anchor)).unwrap();
        let on_anchor = chain.joint_forces().bottom_on_anchor_n;
        println!(
            "distance {distance} m: hose force on the miner along ship->miner {:.1} N, vertical {:.1} N",
            on_anchor.x, on_anchor.z
        );
    }
}

/// A digest of the static start's every number over STATIC_DRAWS draws of the bench's ranges (its own
/// seed, not the bench's draws): a change that claims to move no number prints the same line before and
/// after. Each draw's outcome bits (every body's position and orientation, or the error) go into one
/// running FNV-1a hash.
fn diagnose_static_digest() {
    use rand::{Rng, SeedableRng};
    let config = deepsea_core::test_support::paper_config();
    let draws: usize = std::env::var("STATIC_DRAWS").ok().and_then(|s| s.parse().ok()).unwrap_or(100);
    let ranges = deepsea_core::run::bench::static_draw_ranges();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let mut pick = |r: [f64; 2]| r[0] + (r[1] - r[0]) * rng.random::<f64>();
    let mut hash = 0xcbf29ce484222325u64;
    let mut mix = |bits: u64| {
        for byte in bits.to_le_bytes() {
            hash = (hash ^ byte as u64).wrapping_mul(0x100000001b3);
        }
    };
    let mut converged = 0;
    for _ in 0..draws {
        let (surface, bottom) = (pick(ranges.surface_speed_m_s), pick(ranges.bottom_speed_m_s));
        let (direction, turn) = (pick(ranges.surface_direction_deg), pick(ranges.turn_with_depth_deg));
        let (distance, bearing, yaw) = (pick(ranges.ship_to_miner_m), pick(ranges.bearing_deg), pick(ranges.yaw_deg));
        let current = CurrentProfile::linear_in_depth(surface, bottom, direction, turn, config.water.depth_m);
        let b = bearing.to_radians();
        match CoupledSystem::new(&config, [distance * b.cos(), distance * b.sin()], yaw.to_radians(), [0.0; 2], current)
        {
            Ok(system) => {
                converged += 1;
                let state = &system.chain.state;
                for (p, q) in state.position_m.iter().zip(&state.orientation) {
                    for v in p.iter().chain(q.coords.iter()) {
                        mix(v.to_bits());
                    }
                }
            }
            Err(e) => e.to_string().bytes().for_each(|c| mix(c as u64)),
        }
    }
    println!("static digest over {draws} draws: {hash:016x}, {converged} converged");
}

const STUDIES: &[(&str, fn())] = &[
    ("static_digest", diagnose_static_digest),
    ("static_stiffness", diagnose_static_stiffness),
    ("cross_current", diagnose_cross_current),
    ("indefinite_directions", diagnose_indefinite_directions),
    ("asymmetry", diagnose_asymmetry),
    ("isotropic_connectors", diagnose_isotropic_connectors),
    ("continuation", diagnose_continuation),
    ("in_plane_stability", diagnose_in_plane_stability),
    ("bench_static", diagnose_bench_static),
    ("hose_end_force", diagnose_hose_end_force),
];

fn main() {
    deepsea_core::test_support::run_study("static_3d_studies", STUDIES);
}
