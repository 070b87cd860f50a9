//! Speed measurements behind `deepsea bench`. Timing lives here, never in tests.

use std::time::Instant;

use crate::config::SystemConfig;
use crate::error::Result;
use crate::miner::Miner;
use crate::terrain::Seafloor;

/// One benchmark's outcome.
#[derive(Debug, Clone, serde::Serialize)]
pub struct BenchReport {
    pub target: &'static str,
    pub sim_s_per_wall_s: f64,
    pub threads: usize,
    pub dt_s: f64,
    pub elements_per_track: usize,
    pub sim_duration_s: f64,
    pub wall_s: f64,
    pub steps: u64,
}

/// The miner alone on one thread at the configured step, driving straight at 0.5 m/s then turning, so
/// both the symmetric and the sliding contact paths are timed.
pub fn bench_miner(config: &SystemConfig, sim_duration_s: f64) -> Result<BenchReport> {
    let floor = Seafloor::flat_at_depth(config.water.depth_m);
    let mut miner = Miner::new(config);
    let dt = config.solver.dt_s;
    let steps = (sim_duration_s / dt).ceil().max(1.0) as u64;
    let start = Instant::now();
    for k in 0..steps {
        let t = k as f64 * dt;
        let command = if t < 0.5 * sim_duration_s { [0.5, 0.5] } else { [0.3, 0.5] };
        miner.step(&floor, command, dt)?;
    }
    let wall_s = start.elapsed().as_secs_f64();
    let simulated = steps as f64 * dt;
    Ok(BenchReport {
        target: "miner",
        sim_s_per_wall_s: simulated / wall_s.max(1e-12),
        threads: 1,
        dt_s: dt,
        elements_per_track: miner.params.elements_per_track,
        sim_duration_s: simulated,
        wall_s,
        steps,
    })
}

/// Ship + lift pipe + buffer (the hose's static shape is not available yet) on one thread at the
/// configured pipeline step, with heave and a 0.4 m/s tow; also times the static solve.
pub fn bench_pipe(config: &SystemConfig, sim_duration_s: f64) -> Result<PipeBenchReport> {
    use crate::ocean::CurrentProfile;
    use crate::pipe::{build_pipeline, prestretch_hanging, Integrator};
    use crate::ship::Ship;
    use nalgebra::Vector3;

    let static_start = Instant::now();
    let (mut chain, layout) = build_pipeline(config, Vector3::zeros(), CurrentProfile::still(), false);
    prestretch_hanging(&mut chain, layout.buffer_index + 1, 0.0);
    chain.solve_static(50)?;
    let static_solve_s = static_start.elapsed().as_secs_f64();
    let mut ship = Ship::new(&config.ship, 0.0, 0.0);
    let dt = config.solver.pipe_dt_s;
    let integrator = Integrator::LinearlyImplicit { refresh_s: config.solver.pipe_jacobian_refresh_s };
    let steps = (sim_duration_s / dt).ceil().max(1.0) as u64;
    let start = Instant::now();
    let mut t = 0.0;
    for _ in 0..steps {
        ship.advance([0.4, 0.0], dt);
        t += dt;
        let (p, v) = ship.hang_off(t);
        chain.top.point_m = p;
        chain.top.velocity_m_s = v;
        chain.step(dt, integrator)?;
    }
    let wall_s = start.elapsed().as_secs_f64();

    // Baseline in the same run: the same model stepped explicitly at 0.25 ms (the converged reference
    // of the tests; its largest stable step is about 1 ms), for 10 simulated seconds.
    let (mut reference, _) = build_pipeline(config, Vector3::zeros(), CurrentProfile::still(), false);
    prestretch_hanging(&mut reference, layout.buffer_index + 1, 0.0);
    let mut ship = Ship::new(&config.ship, 0.0, 0.0);
    let explicit_dt = 2.5e-4;
    let explicit_steps = (10.0 / explicit_dt) as u64;
    let explicit_start = Instant::now();
    let mut t = 0.0;
    for _ in 0..explicit_steps {
        let (p, v) = ship.hang_off(t);
        reference.top.point_m = p;
        reference.top.velocity_m_s = v;
        ship.advance([0.4, 0.0], explicit_dt);
        t += explicit_dt;
        reference.step(explicit_dt, Integrator::Explicit)?;
    }
    let explicit_rate = explicit_steps as f64 * explicit_dt / explicit_start.elapsed().as_secs_f64().max(1e-12);
    let rate = steps as f64 * dt / wall_s.max(1e-12);
    Ok(PipeBenchReport {
        explicit_baseline_sim_s_per_wall_s: explicit_rate,
        ratio_to_explicit_baseline: rate / explicit_rate,
        target: "pipe",
        components: "ship + lift_pipe + buffer",
        sim_s_per_wall_s: rate,
        threads: 1,
        dt_s: dt,
        jacobian_refresh_s: config.solver.pipe_jacobian_refresh_s,
        lift_pipe_elements: layout.lift_elements,
        hose_elements: 0,
        static_solve_s,
        sim_duration_s: steps as f64 * dt,
        wall_s,
        steps,
    })
}

#[derive(Debug, Clone, serde::Serialize)]
pub struct PipeBenchReport {
    pub target: &'static str,
    pub explicit_baseline_sim_s_per_wall_s: f64,
    pub ratio_to_explicit_baseline: f64,
    pub components: &'static str,
    pub sim_s_per_wall_s: f64,
    pub threads: usize,
    pub dt_s: f64,
    pub jacobian_refresh_s: f64,
    pub lift_pipe_elements: usize,
    pub hose_elements: usize,
    pub static_solve_s: f64,
    pub sim_duration_s: f64,
    pub wall_s: f64,
    pub steps: u64,
}
