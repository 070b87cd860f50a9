//! The hot functions of a coupled step, each timed alone on the paper system's pipeline at its mode I
//! start (ship above, hose to the miner): one load evaluation of the chain, the closed-form Jacobians
//! the step factors and the finite-difference stiffness the tests check them against, a
//! block-tridiagonal factor and solve of the step's size, one pipeline step, one miner step, and one
//! coupled step cruising and turning (the steps stepped in place, as a run steps them).
//! Run: `cargo bench -p deepsea_core --bench hot` (add `-- --quick` for a short look).

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use deepsea_core::physics::{CoupledSystem, CurrentProfile, Integrator, Miner, Seafloor};
use deepsea_core::test_support::paper_config;
use nalgebra::Vector6;

fn coupled() -> CoupledSystem {
    let config = paper_config();
    // The miner 50 m ahead of the ship, as a mode I episode starts.
    CoupledSystem::new(&config, [50.0, 0.0], 0.0, [0.0, 0.0], CurrentProfile::still())
        .expect("the static start converges")
}

fn pipeline(c: &mut Criterion) {
    let system = coupled();
    let chain = system.chain.clone();
    let n = chain.len();
    c.bench_function(&format!("pipe: load evaluation ({n} bodies)"), |b| b.iter(|| black_box(chain.joint_forces())));
    c.bench_function("pipe: closed-form Jacobians (K and C)", |b| b.iter(|| black_box(chain.tangent_jacobians())));
    c.bench_function("pipe: finite-difference stiffness (central, the tests' reference)", |b| {
        b.iter(|| black_box(chain.stiffness_matrix()))
    });

    // The step matrix's shape: mass blocks on the diagonal plus dt^2 times the stiffness.
    let dt = paper_config().solver.pipe_dt_s;
    let mut a = chain.stiffness_matrix();
    for (i, m) in chain.mass_matrix().into_iter().enumerate() {
        a.diag[i] = m - a.diag[i] * (dt * dt);
        a.lower[i] *= -(dt * dt);
        a.upper[i] *= -(dt * dt);
    }
    c.bench_function("math: block-tridiagonal factor", |b| b.iter(|| black_box(a.factor())));
    let factors = a.factor().expect("the step matrix factors");
    let rhs: Vec<Vector6<f64>> = (0..n).map(|i| Vector6::repeat(i as f64)).collect();
    c.bench_function("math: block-tridiagonal solve", |b| {
        b.iter(|| {
            let mut x = rhs.clone();
            factors.solve_in_place(&mut x);
            black_box(x)
        })
    });
    c.bench_function("math: block-tridiagonal product", |b| {
        let mut y = vec![Vector6::zeros(); n];
        b.iter(|| {
            a.mul_vec(&rhs, &mut y);
            black_box(&y);
        })
    });

    let integrator = Integrator::from_solver(&paper_config().solver);
    // Stepped in place, as a run steps it (a clone per iteration would time the copy of the stored
    // factors, and a batch of clones set up beforehand steps with a cold cache).
    c.bench_function("pipe: one step (Jacobian reused)", |b| {
        let mut stepped = chain.clone();
        b.iter(|| {
            stepped.step(dt, integrator).expect("steps");
            black_box(stepped.state.position_m[0])
        })
    });
}

fn miner(c: &mut Criterion) {
    let config = paper_config();
    let floor = Seafloor::flat_at_depth(config.water.depth_m);
    let mut m = Miner::new(&config);
    m.place_at_rest(&floor, 0.0, 0.0, 0.0);
    for _ in 0..200 {
        m.step(&floor, [0.5, 0.5], config.solver.dt_s).expect("steps");
    }
    c.bench_function("miner: one step at cruise", |b| {
        b.iter(|| {
            let mut s = m.clone();
            s.step(&floor, [0.5, 0.5], config.solver.dt_s).expect("steps");
            black_box(s.state.position_m.x)
        })
    });
}

fn system(c: &mut Criterion) {
    // 30 s at one speed: the tracks' lag has settled, so the miner cruises (its 0.05 s step); then the
    // same system turning (tracks apart: its adaptive steps, short while the drive's lag changes the slip,
    // longer once the turn is steady).
    let mut cruising = coupled();
    for _ in 0..300 {
        cruising.step([0.5, 0.5], [0.5, 0.0]).expect("steps");
    }
    for (name, tracks) in [("cruising", [0.5, 0.5]), ("turning", [0.3, 0.7])] {
        let mut system = cruising.clone();
        c.bench_function(&format!("coupled: one pipeline step with its miner steps, {name}"), |b| {
            b.iter(|| {
                system.step(tracks, [0.5, 0.0]).expect("steps");
                black_box(system.time_s)
            })
        });
    }
}

criterion_group!(benches, pipeline, miner, system);
criterion_main!(benches);
