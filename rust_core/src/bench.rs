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
