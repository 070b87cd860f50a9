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

/// The default pipeline: ship + lift pipe + buffer + hose, the hose's end held 3 m above the seafloor
/// 50 m from the ship, on one thread at the configured step with heave and a 0.3 m/s tow of ship and hose
/// end together; also times the static solve. The explicit 0.25 ms run of the same system in the same
/// call is the baseline.
pub fn bench_pipe(config: &SystemConfig, sim_duration_s: f64) -> Result<PipeBenchReport> {
    use crate::ocean::CurrentProfile;
    use crate::pipe::{static_pipeline, Chain, Integrator};
    use crate::ship::Ship;
    use nalgebra::Vector3;

    let anchor = Vector3::new(50.0, 0.0, -config.water.depth_m + 3.0);
    let static_start = Instant::now();
    let (chain, layout) = static_pipeline(config, Vector3::zeros(), CurrentProfile::still(), Some(anchor))?;
    let static_solve_s = static_start.elapsed().as_secs_f64();
    let run = |mut chain: Chain, dt: f64, duration: f64, integrator: Integrator| -> Result<f64> {
        let mut ship = Ship::new(&config.ship, 0.0, 0.0);
        let steps = (duration / dt).ceil().max(1.0) as u64;
        let start = Instant::now();
        let mut t = 0.0;
        for _ in 0..steps {
            ship.advance([0.3, 0.0], dt);
            t += dt;
            let (p, v) = ship.hang_off(t);
            chain.top.point_m = p;
            chain.top.velocity_m_s = v;
            if let Some(b) = chain.bottom.as_mut() {
                b.point_m = anchor + Vector3::new(0.3 * t, 0.0, 0.0);
                b.velocity_m_s = Vector3::new(0.3, 0.0, 0.0);
            }
            chain.step(dt, integrator)?;
        }
        Ok(steps as f64 * dt / start.elapsed().as_secs_f64().max(1e-12))
    };
    let dt = config.solver.pipe_dt_s;
    let integrator = Integrator::LinearlyImplicit { refresh_s: config.solver.pipe_jacobian_refresh_s };
    let wall_start = Instant::now();
    let rate = run(chain.clone(), dt, sim_duration_s, integrator)?;
    let wall_s = wall_start.elapsed().as_secs_f64();
    let explicit_rate = run(chain, 2.5e-4, 5.0, Integrator::Explicit)?;
    let steps = (sim_duration_s / dt).ceil().max(1.0) as u64;
    Ok(PipeBenchReport {
        explicit_baseline_sim_s_per_wall_s: explicit_rate,
        ratio_to_explicit_baseline: rate / explicit_rate,
        target: "pipe",
        components: "ship + lift_pipe + buffer + hose",
        sim_s_per_wall_s: rate,
        threads: 1,
        dt_s: dt,
        jacobian_refresh_s: config.solver.pipe_jacobian_refresh_s,
        lift_pipe_elements: layout.lift_elements,
        hose_elements: layout.hose_elements,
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
